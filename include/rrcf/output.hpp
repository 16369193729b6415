#pragma once
// Output files are written whole or not at all: a temporary file beside the
// target, then a rename, so a crash never leaves a torn report.
#include <cstddef>
#include <functional>
#include <string>

namespace rrcf {

// Throws rrcf::Error when `path` exists and !overwrite, is a directory, or
// cannot be written; nothing is left behind on failure.
void write_output(const std::string& path, const std::string& content, bool overwrite);

// A whole text file; rrcf::Error naming it when it cannot be read.
std::string read_text_file(const std::string& path, const std::string& hint);

// The same for content too large to hold in memory: `produce` is called with a
// function that appends bytes to the file.
using ByteSink = std::function<void(const char* data, std::size_t size)>;
void write_output_streamed(const std::string& path, bool overwrite,
                           const std::function<void(const ByteSink&)>& produce);

}  // namespace rrcf
