// legikd: the real-time IK server. Until the server issue lands it only reports its version.
#include <cstdio>
#include <cstring>

#include "legik/version.hpp"

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--version") == 0 || std::strcmp(argv[i], "-V") == 0) {
      std::printf("legikd %s\n", legik::kVersion);
      return 0;
    }
  }
  std::printf("legikd %s (the server is not built yet: see the issue list)\n", legik::kVersion);
  return 0;
}
