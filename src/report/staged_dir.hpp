#pragma once
// A directory written whole (private to src/report/): the atlas' and an atlas
// shard's.
#include <filesystem>
#include <functional>
#include <string>

namespace rrcf::report {

// Runs fill(staging) on a sibling of DIR, then puts it in DIR's place with one
// rename (an existing DIR, allowed only with `overwrite` and only when it is an
// atlas or a shard, check_atlas_dir, moved aside first and back where the
// rename fails). Nothing is left at DIR or beside it when fill throws (rethrown)
// or a rename fails (OutputError).
void write_dir_whole(const std::string& dir, bool overwrite,
                     const std::function<void(const std::filesystem::path& staging)>& fill);

}  // namespace rrcf::report
