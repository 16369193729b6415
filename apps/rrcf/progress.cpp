#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace rrcf::cli {

ProgressLine::ProgressLine(bool quiet) : on_(!quiet && ::isatty(STDERR_FILENO)) {}

ProgressLine::~ProgressLine() { clear(); }

std::string human_count(double n) {
    if (n >= 1e9) return fmt::format("{:.1f} G", n / 1e9);
    if (n >= 1e6) return fmt::format("{:.1f} M", n / 1e6);
    if (n >= 1e4) return fmt::format("{:.0f} k", n / 1e3);
    return fmt::format("{:.0f}", n);
}

void ProgressLine::states(const std::string& what, std::uint64_t done, std::uint64_t total, const std::string& extra,
                          const std::string& unit, bool at_most) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    const bool new_phase = what != what_;
    if (new_phase) started_ = now, what_ = what;  // a new phase: its own rate, drawn at once
    if (drawn_ && !new_phase && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - started_).count();
    const double rate = s > 0.05 ? static_cast<double>(done) / s : 0;
    std::string text = what + ": ";
    if (total && at_most) {
        text += fmt::format("{} of at most {} {}", human_count(static_cast<double>(done)),
                            human_count(static_cast<double>(total)), unit);
    } else if (total) {
        text += fmt::format("{:.0f}% ({} of {} {})", 100.0 * static_cast<double>(done) / static_cast<double>(total),
                            human_count(static_cast<double>(done)), human_count(static_cast<double>(total)), unit);
    } else {
        text += human_count(static_cast<double>(done)) + " " + unit;
    }
    if (!extra.empty()) text += ", " + extra;
    if (rate > 0) text += ", " + (rate < 10 ? fmt::format("{:.1f}", rate) : human_count(rate)) + " " + unit + "/s";
    if (total && rate > 0 && done < total)
        text += fmt::format(", ETA {}{:.0f} s", at_most ? "≤ " : "", static_cast<double>(total - done) / rate);
    draw(text);
}

void ProgressLine::phase(const std::string& what) {
    if (!on_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    what_ = what;
    draw(what + "…");
}

void ProgressLine::draw(const std::string& text) {
    std::fprintf(stderr, "\r\033[K%s", text.c_str());  // \033[K: erase the rest of the previous line
    std::fflush(stderr);
    drawn_ = true;
}

void ProgressLine::clear() {
    if (!on_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!drawn_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
}

}  // namespace rrcf::cli
