#include "config/config_error.hpp"
