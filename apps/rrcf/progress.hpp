#pragma once
// A progress line on stderr: shown only when stderr is a terminal and the
// command is not --quiet, redrawn at most five times a second, erased when it
// is destroyed; a new phase is drawn at once. Thread-safe.
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace rrcf::cli {

class ProgressLine {
public:
    explicit ProgressLine(bool quiet);
    ~ProgressLine();
    ProgressLine(const ProgressLine&) = delete;
    ProgressLine& operator=(const ProgressLine&) = delete;

    bool on() const { return on_; }
    // "what: 1.2 M states, 13.0 M states/s" (`total` 0: unknown), or with a
    // total "what: 45% (4.5 M of 10 M states), 1.2 M states/s, ETA 3 s", in
    // the phase's own unit ("passes", "slabs").
    // With `at_most`, total only bounds the work (a search visits at most the
    // space): "1.2 M of at most 10 M states … ETA ≤ 8 s".
    void states(const std::string& what, std::uint64_t done, std::uint64_t total = 0, const std::string& extra = "",
                const std::string& unit = "states", bool at_most = false);
    // A phase without a count: "what…" until the next line.
    void phase(const std::string& what);
    void clear();  // erase the line (before other output)

private:
    void draw(const std::string& text);

    const bool on_;
    std::mutex mutex_;
    std::chrono::steady_clock::time_point started_, last_;
    std::string what_;
    bool drawn_ = false;
};

// Seconds since it was made, for the phase timings of -v.
struct Stopwatch {
    std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
    double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); }
};

// "1.2 M", "350 k", "999": a count for a person.
std::string human_count(double n);

}  // namespace rrcf::cli
