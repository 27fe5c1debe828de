// placeholder replaced below
#include "tools/commands.hpp"
namespace legik::cli {
void add_bench(CLI::App&, int&) {}
}  // namespace legik::cli
