// libFuzzer target: the batch directory's readers on arbitrary bytes: each
// line as a summary row, the whole as a seed error record, then as batch.json.
#include <sstream>
#include <string>

#include "batch/batch_files.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    std::istringstream lines(text);
    int lineno = 0;
    for (std::string line; std::getline(lines, line) && lineno < 64;) {
        try {
            (void)rrcf::batch_files::read_summary_line(line, "summary.jsonl", ++lineno);
        } catch (const rrcf::Error&) {}
    }
    try {
        (void)rrcf::batch_files::read_seed_error(text, "errors/x.json");
    } catch (const rrcf::Error&) {}
    try {
        const rrcf::batch_files::Manifest m = rrcf::batch_files::read_manifest(fuzz_file(data, size, ".batch.json"));
        (void)rrcf::batch_files::manifest_text(m);
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
