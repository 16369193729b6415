#pragma once

namespace rrcf {
inline constexpr const char* kVersion = "0.1.0";
}
