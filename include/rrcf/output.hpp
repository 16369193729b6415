#pragma once
// Output files are written whole or not at all: a temporary file beside the
// target, then a rename, so a crash never leaves a torn report.
#include <string>

namespace rrcf {

// Throws rrcf::Error when `path` exists and !overwrite, is a directory, or
// cannot be written; nothing is left behind on failure.
void write_output(const std::string& path, const std::string& content, bool overwrite);

}  // namespace rrcf
