#pragma once
// Output files are written whole or not at all: a temporary file beside the
// target, then a rename, so a crash never leaves a torn report. A run with
// several outputs stages them all (PendingOutput) and renames them only once
// every one is written, so a failure leaves none of them.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace rrcf {

// Throws rrcf::Error (an OutputError) when `path` exists and !overwrite, is a
// directory or a symbolic link (rrcf never writes through one), or its
// directory is missing or not writable: the check a command makes before any work.
void check_output_path(const std::string& path, bool overwrite);

// An rrcf::Error raised by writing, not by the input: a full disk, a missing
// directory, a permission. Batches tell it from a seed's own failure.
class OutputError;

using ByteSink = std::function<void(const char* data, std::size_t size)>;

// One output written to its temporary file (fsynced), renamed into place by
// commit(); removed by the destructor when never committed. Throws like
// check_output_path, or OutputError when the bytes cannot be written.
class PendingOutput {
public:
    PendingOutput(std::string path, bool overwrite, const std::function<void(const ByteSink&)>& produce);
    PendingOutput(std::string path, bool overwrite, const std::string& content);
    PendingOutput(PendingOutput&& other) noexcept;
    PendingOutput& operator=(PendingOutput&&) = delete;
    PendingOutput(const PendingOutput&) = delete;
    ~PendingOutput();
    void commit();

private:
    friend void commit_all(std::vector<PendingOutput>& outputs);
    std::string path_, tmp_;
};

// Puts every staged output in place, in order. When one cannot be, those put
// before it are undone (a file one replaced is restored) and the rest removed,
// so a failure leaves the outputs as they were and a rerun can write them.
void commit_all(std::vector<PendingOutput>& outputs);

// One output, staged and committed at once.
void write_output(const std::string& path, const std::string& content, bool overwrite);
// The same for content too large to hold in memory: `produce` is called with a
// function that appends bytes to the file.
void write_output_streamed(const std::string& path, bool overwrite,
                           const std::function<void(const ByteSink&)>& produce);

// A whole text file; rrcf::Error naming it when it cannot be read.
std::string read_text_file(const std::string& path, const std::string& hint);

}  // namespace rrcf
