#pragma once
#include <string>

namespace rrcf::test {
std::string reference_dir();  // .../reference/taxi-v3
}
