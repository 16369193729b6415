#!/usr/bin/env python3
"""make mutate: how many plausible one-line bugs the test suite catches.

Each mutant below replaces one snippet of the source (which must occur exactly
once) in a scratch copy of the tree (build-mutate/tree), rebuilds it
incrementally and runs the tests; the mutant is killed when a test fails (or the
build breaks), and survives when every test passes. Prints killed/total, the
survivors, and writes build-mutate/result.md.
Not part of `make test` (it rebuilds once per mutant), but its list is: the ctest
entry `mutants_apply` runs `--check`, so a change that moves a snippet updates
its mutant in the same commit.

Usage: mutate.py [SOURCE_DIR] [--only 'SUBSTRING|SUBSTRING...'] [--fast] [--check]
  --only   mutants whose file or description contains one of the substrings
  --fast   per mutant, only the unit tests and the ctest entries of its layer (LAYER_TESTS)
  --check  only check that every mutant applies exactly once to SOURCE_DIR; exit 1 naming those that do not"""
import os
import re
import shutil
import subprocess
import sys
import time

# (file, original, mutant, what the mistake would be)
MUTANTS = [
    # the search
    ("src/core/certify.cpp", "if (end.cut_short && nearest_invalid < nearest) ex.complete",
     "if (nearest_invalid < nearest) ex.complete", "constraints: a found rho certified as unknown"),
    ("src/core/certify.cpp", "ex.complete.tied_minima = nearest < end.settled_below;",
     "ex.complete.tied_minima = nearest <= end.settled_below;", "ties claimed complete one layer early"),
    ("src/core/certify.cpp", "ex.complete.radius = nearest <= end.settled_below;",
     "ex.complete.radius = nearest < end.settled_below;", "rho not claimed when it is proven"),
    ("src/core/search.cpp", "if (!claims_.nearest || c.distance < *claims_.nearest) {",
     "if (!claims_.nearest || c.distance <= *claims_.nearest) {", "ties dropped from the minimal set"),
    ("src/core/search.cpp", "if (budget && *budget - used < allowed) {",
     "if (budget && *budget - used <= allowed) {", "a budget that suffices reported as a stop"),
    ("src/core/search.cpp", "opt_.max_depth && hops + 1 > *opt_.max_depth;",
     "opt_.max_depth && hops > *opt_.max_depth;", "max_depth off by one"),
    ("src/core/search.cpp", "if (opt_.validity && !opt_.validity->valid(t)) {",
     "if (false && opt_.validity && !opt_.validity->valid(t)) {", "invalid states asked"),
    ("src/core/search.cpp", "if (opt_.mode == Mode::cutoff && claims_.nearest && current_ > *claims_.nearest) {",
     "if (opt_.mode == Mode::cutoff && claims_.nearest && current_ > *claims_.nearest + 1) {",
     "cutoff stops one layer late"),
    ("src/batch/checkpoint.cpp", "[](const Json& j, SearchClaims& c) { c.truncated = j.get<bool>(); }},",
     "[](const Json& j, SearchClaims& c) { c.truncated = false && j.get<bool>(); }},",
     "a checkpoint forgets that a bound cut the search"),
    ("src/core/certify.cpp", "ex.metric_minimal = ex.status == CounterfactualStatus::found && nearest_invalid >= nearest;",
     "ex.metric_minimal = ex.status == CounterfactualStatus::found;", "metric minimality claimed past an invalid state"),
    # the metric walk
    ("src/core/metric_walk.cpp", "ex.complete.radius = g.nearest ? *g.nearest <= settled_below_",
     "ex.complete.radius = g.nearest ? *g.nearest < settled_below_", "ball: rho not claimed when proven"),
    ("src/core/metric_walk.cpp", ": !g.nearest && whole_space ? CounterfactualStatus::proven_absent",
     ": !g.nearest ? CounterfactualStatus::proven_absent", "ball: absence claimed without the whole space"),
    ("src/core/metric_walk.cpp", "if (valid && ask_.size() >= ask_left) break;",
     "if (valid && ask_.size() > ask_left) break;", "the walk passes its query budget"),
    ("src/core/metric_walk.cpp", "if (opt_.max_distance && dt > *opt_.max_distance) {",
     "if (opt_.max_distance && dt >= *opt_.max_distance) {", "the walk's ball one short"),
    # the space
    ("include/rrcf/space.hpp", "return w * (delta < n - delta ? delta : n - delta);",
     "return w * delta;", "cyclic distance without the wrap"),
    ("include/rrcf/space.hpp", "case FactorKind::categorical: return w;",
     "case FactorKind::categorical: return w * delta;", "categorical distance by position"),
    ("include/rrcf/space.hpp", "inline bool perturbable(const Factor& f) { return !f.frozen && f.size > 1; }",
     "inline bool perturbable(const Factor& f) { return f.size > 1; }", "frozen factors perturbed"),
    ("include/rrcf/space.hpp", "const std::uint64_t down = p == 0 ? f.size - 1 : p - 1;",
     "const std::uint64_t down = p == 0 ? 0 : p - 1;", "cyclic neighbours without the wrap"),
    ("src/core/space.cpp", "d += factor_distance(space, j, position(space, a, j), position(space, b, j));",
     "d = std::max(d, factor_distance(space, j, position(space, a, j), position(space, b, j)));",
     "distance as a maximum, not a sum"),
    # validity and states
    ("src/spec/validity.cpp", "if (position(space, s, j) != p) {", "if (position(space, s, j) == p) {",
     "forbid matches the wrong states"),
    ("src/spec/validity.cpp", "evaluators_.local().violated(space_, s) < 0;", "evaluators_.local().violated(space_, s) <= 0;",
     "the first constraint ignored"),
    ("src/spec/state.cpp", "if (v >= f.lo && p < f.size) return p;", "if (v >= f.lo && p <= f.size) return p;",
     "a value one past the range accepted"),
    ("src/spec/spec.cpp", "if (hi < lo)\n", "if (hi < lo - 1)\n", "an empty range accepted"),
    # tables
    ("src/policy/table.cpp", "if (hashed_.count(s)) return lines_[s];", "if (hashed_.count(s)) return 0;",
     "hashed tables accept duplicate rows"),
    ("src/policy/npy_policy.cpp", "if (a < 0 || a >= actions_ ||", "if (a < 0 || a > actions_ ||",
     "an NPY action one past the last accepted"),
    ("src/policy/npy_policy.cpp", "if (h_.big_endian && sizeof(T) > 1) {", "if (false && h_.big_endian && sizeof(T) > 1) {",
     "big-endian NPY read as little-endian"),
    ("src/policy/csv_policy.cpp", "if (cells.size() != header.size())", "if (cells.size() > header.size())",
     "short CSV rows accepted"),
    ("src/policy/cached_policy.cpp", "open.erase(std::unique(open.begin(), open.end()), open.end());",
     "", "the cache asks a repeated state twice"),
    # reports
    ("src/report/json_report.cpp", '{"tied_minima", ex_.complete.tied_minima}', '{"tied_minima", ex_.complete.radius}',
     "tied_minima written from the wrong field"),
    ("src/report/json_report.cpp", '{"index", ex_.seed},', '{"index", ex_.seed + 1},', "the seed index off by one"),
    ("src/report/region_mask.cpp", "const std::size_t m = std::min<std::size_t>(64, n - i);",
     "const std::size_t m = std::min<std::size_t>(63, n - i);", "the dense mask drops the last state of each word"),
    ("src/report/region_mask.cpp", "list[next] < at + n; ++next)", "list[next] < at + n - 1; ++next)",
     "the sparse mask loses the states at a chunk's last byte"),
    ("src/report/report_reader.cpp", "if (index.count() != s)", "if (false)", "a report's index not checked"),
    # batch, merge, checkpoint, verify
    ("src/batch/batch_files.cpp", 'if (a.targets != b.targets) return "its targets differ";', "",
     "resume and merge ignore --target"),
    ("src/batch/merge.cpp", "if (row.position % first.shard.count != shard.manifest.shard.index)", "if (false)",
     "merge takes seeds of another shard"),
    ("src/batch/checkpoint.cpp", "if (sum.substr(7) != files::sha256_of_bytes(rest))", "if (false)",
     "checkpoint body not checksummed"),
    ("src/batch/checkpoint.cpp", '{"seed", "it is for another seed state", true},', "",
     "a checkpoint of another seed accepted"),
    ("src/verify/verify.cpp", "        if (a == r_.seed_action) fail(where + \": takes the seed action \" + label(a));\n", "",
     "verify accepts a counterfactual with the seed action"),
    # hostile inputs, round three: the readers every input goes through
    ("src/util/json_input.cpp", "if (depth >= max_depth_)", "if (depth > max_depth_)", "JSON one level deeper than allowed"),
    ("src/util/json_input.cpp", "if (!open_.empty() && !open_.back().insert(parsed.get<std::string>()).second)",
     "if (false)", "JSON duplicate keys accepted"),
    ("src/spec/yaml_util.cpp", "                    if (!fresh)\n", "                    if (false)\n",
     "YAML duplicate keys accepted"),
    ("src/spec/yaml_util.cpp", "        } else if (node.IsMap()) {", "        } else if (node.IsMap() && false) {",
     "YAML duplicates looked for only in sequences"),
    ("src/util/utf8.cpp", "return (c >= 0x80 && c <= 0x9f) ||", "return false ||", "C1 controls printed raw"),
    ("src/util/utf8.cpp", "if (n == 0 || ((u < 0x20 || u == 0x7f) && kept.find(text[i]) == std::string_view::npos)) {",
     "if (n == 0 || (u < 0x20 && kept.find(text[i]) == std::string_view::npos)) {", "DEL printed raw"),
    ("src/report/text_report.cpp", 'return utf8::printable(out.str(), "\\n");', "return out.str();",
     "the text report prints labels raw"),
    ("src/policy/process_protocol.cpp", "if (utf8::printable(hello.name) != hello.name)", "if (false)",
     "a program's name with control characters accepted"),
    ("src/spec/spec.cpp", "if (actions.size() > kMaxActions)", "if (actions.size() > 2 * kMaxActions)",
     "more actions than the cache holds"),
    ("src/spec/spec.cpp", "if (factors.size() > kMaxFactors)", "if (false)", "factors without a bound"),
    ("src/batch/seeds.cpp", "if (l.size() > kMaxLine)", "if (false)", "seed lines without a bound"),
    ("src/util/files.cpp", "(S_ISCHR(st.st_mode) && !::isatty(STDIN_FILENO))", "false",
     "a device on stdin read until the cap"),
    # outputs: links, all or nothing
    ("src/util/output.cpp", "        if (S_ISLNK(st.st_mode))\n", "        if (false)\n", "outputs written through links"),
    ("src/util/output.cpp", "            undo(placed);\n", "", "a failed rename leaves the outputs renamed before it"),
    ("src/util/output.cpp", "if (::lstat(o.path_.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {",
     "if (false) {", "a failed rename loses the files --overwrite replaced"),
    ("src/report/atlas_files.cpp", "if (!known || !e.is_regular_file() || e.is_symlink())", "if (false)",
     "atlas --overwrite removes a directory of other files"),
    ("src/batch/batch.cpp", "O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644", "O_RDWR | O_CREAT | O_CLOEXEC, 0644",
     "the batch lock follows a planted link"),
    ("src/batch/batch.cpp", "if (fs::is_symlink(fs::symlink_status(dir_ / sub, ec))) throw", "if (false) throw",
     "batch writes reports through a planted reports/ link"),
    ("src/batch/batch.cpp", "O_WRONLY | O_APPEND | O_CLOEXEC | O_NOFOLLOW", "O_WRONLY | O_APPEND | O_CLOEXEC",
     "the summary appended through a planted link"),
    # modules and programs
    ("src/util/plugin.cpp", "    module.fd = -1;\n    return api;", "    return api;",
     "a second module taken for the first (ONNX + PNG in one process)"),
    ("src/util/plugin.cpp", "if (size < sizeof eh || ::pread(fd, &eh, sizeof eh, 0) != static_cast<ssize_t>(sizeof eh))",
     "if (false)", "a module shorter than its ELF header mapped"),
    ("src/util/child_process.cpp", "    warden_ = start_warden(pid_, lifeline_);\n", "",
     "a program's processes outlive rrcf killed by SIGKILL"),
    ("tools/sb3_to_onnx.py", "    if len(names) != len(listed):", "    if False:", "the converter takes one of two entries"),
    ("tools/sb3_to_onnx.py", "        if os.path.islink(target):", "        if False:", "the converter writes through links"),
    # what a new user hits first (issue 29)
    ("src/batch/diff.cpp", "if (!cutoff || Key{c.distance, c.state} <= *cutoff)", "if (true)",
     "diff compares a bounded list past what it lists"),
    ("src/batch/diff.cpp", "if (const auto it = in_b.find(state); it != in_b.end() && it->second != action)",
     "if (const auto it = in_b.find(state); false)", "diff does not name a changed action"),
    ("src/report/report_reader.cpp", "if (n > listed && !limit)", "if (false)",
     "a list that lost an entry read as a bounded listing"),
    ("src/report/json_report.cpp", "if (l_.minimal < ex_.minimal.size())  //", "if (false)  //",
     "a cut minimal list written without its bound"),
    ("src/report/comparison.cpp",
     "bool boundary_only(const ComparedResult& r) { return r.status == CounterfactualStatus::found && !r.metric_minimal; }",
     "bool boundary_only(const ComparedResult& r) { return false; }", "compare shows rho without its caveat"),
    ("src/batch/batch_files.cpp", "    row.metric_minimal = r.metric_minimal;\n", "",
     "summaries without metric_minimal"),
    ("src/util/spelling.cpp", "row[j] = std::min(row[j], before[j - 2] + 1);", "row[j] = std::min(row[j], before[j - 2] + 2);",
     "a swap of two letters counted as two edits"),
    ("src/batch/batch.cpp", "if (decile > last_decile_ && now - last_log_ >= kLogEvery) {", "if (decile > last_decile_) {",
     "a short batch logs its progress off a terminal"),
    ("src/policy/policy_file.cpp", "if (!std::filesystem::exists(path, ec))  // as for --spec", "if (false)  // as for --spec",
     "a missing policy without its hint"),
    ("src/policy/process_policy.cpp", "        if (interrupted_with(f))\n", "        if (false)\n",
     "a scheduler's signal to rrcf and its program read as the program's failure"),
    ("src/batch/batch.cpp", "        return parse_shard(std::to_string(id / step) + \"/\" + std::to_string(*count));",
     "        return parse_shard(std::to_string(0) + \"/\" + std::to_string(*count));",
     "a one-task rerun computes shard 0"),
    ("src/batch/batch.cpp", "    if (*n == 1)\n", "    if (false)\n", "a one-task array taken for the whole batch"),
    ("src/batch/batch.cpp", "return parse_shard(std::to_string((id - min) / step)", "return parse_shard(std::to_string(id - min)",
     "stepped arrays ignore the step"),
    ("src/batch/batch_status.cpp", "        else if (fs::is_regular_file(dir / \"errors\" / (m.ids[i] + \".json\"), ec))",
     "        else if (false)", "status counts failed seeds as pending"),
    ("src/batch/batch_status.cpp", "for (std::size_t i = m.shard.index; i < m.ids.size(); i += m.shard.count) {",
     "for (std::size_t i = 0; i < m.ids.size(); ++i) {", "status counts every shard's seeds in each"),
    ("src/batch/batch_files.cpp", "return e.position == seed.position && same ? std::optional(row_from_error(e))",
     "return e.position == seed.position ? std::optional(row_from_error(e))",
     "resume keeps the error record of a seed that was fixed"),
    ("src/verify/verify.cpp", "return answers_.count(s) > 0 || !valid(s); }),", "return answers_.count(s) > 0; }),",
     "verify asks the policy about an invalid state a report lists"),
    ("src/render/render_png.cpp", "        svg.replace(from, to - from, std::to_string(static_cast<long>(value + 0.5)));\n", "",
     "--scale leaves a PNG at its size"),
    ("src/render/picture.hpp", "\"#E69F00\", \"#0072B2\", \"#009E73\", \"#CC79A7\",",
     "\"#E69F00\", \"#56B4E9\", \"#009E73\", \"#F0E442\",", "the palette's first four back to orange and yellow side by side"),
    ("src/render/panel_svg.cpp", "if (!vertical || !horizontal) out.assign", "if (false) out.assign",
     "--arrows reads MiniGrid's turns (left, right) as moves"),
    ("src/render/panel_svg.cpp", "        case Direction::down: angle = 90; break;\n",
     "        case Direction::down: angle = 270; break;\n", "a down arrow drawn pointing up"),
    ("src/render/panel_svg.cpp", "room.every = std::max(1, static_cast<int>(std::ceil((widest + 4) / cell)));",
     "room.every = 1;", "column ticks wider than a cell drawn on every column, overlapping"),
    ("src/render/render_svg.cpp", "if (show_region_ && pic_.region.count(s)) return pic_.seed_action;", "",
     "--arrows leaves the region's states without arrows"),
    ("src/render/render_atlas.cpp", "picture::draw_overlay(svg_, frame_, kCell, px, py, 1);", "",
     "the atlas picture drops the landmarks and walls"),
    ("src/render/render_comparison.cpp", "x += column_w[p] + kGap;", "x += root_size(one, \" width=\\\"\") + kGap;",
     "compare's side-by-side columns not aligned"),
    ("src/spec/observation_yaml.cpp", "                if (used == static_cast<std::size_t>(at))\n",
     "                if (false)\n", "a template position given to two factors, the later one silently wins"),
    ("src/spec/observation_yaml.cpp", "for (const YAML::Node& n : kv.second) positions.push_back(n);",
     "positions.push_back(kv.second[0]);", "a slot list keeps its first position only"),
    ("apps/rrcf/cmd_check.cpp", "if (!validity || validity->valid(s)) states.push_back(s);", "states.push_back(s);",
     "check --observation all prints invalid states too"),
    ("tools/sb3_to_onnx.py", "        if first.in_features != spec_width:\n", "        if False:\n",
     "--spec accepts a network of another width than the spec's observation block"),
    ("tools/sb3_to_onnx.py", "    if spec_path:  # no encoding key", "    if False:  # no encoding key",
     "--spec writes an encoding that overrides the spec's observation block"),
    ("tools/sb3_to_onnx.py", "    if \"activation_fn\" not in kwargs:", "    if False:",
     "the converter refuses A2C files, whose pickled policy_kwargs name their optimizer"),
    ("tools/sb3_to_onnx.py", "        os.fchmod(fd, 0o666 & ~current_umask())", "        pass",
     "the converter's outputs are left at mkstemp's 0600"),
    ("tools/gym_spec.py", "        os.fchmod(fd, 0o666 & ~mask)", "        pass", "gym_spec's spec left at mkstemp's 0600"),
    ("python/rrcf/gym_spec.py", "runs.setdefault(x, [y, y])[1] = y + 1", "runs.setdefault(x, [y, y])[1] = y",
     "gym_spec's Taxi walls one row short"),
    ("tools/thesis_minigrid_imitation.py", "                n[\"objects\"].sort(key=lambda o: (o[0], o[3], o[4]))",
     "                n[\"objects\"].sort(key=lambda o: (-o[0], o[4], o[3]))",
     "the imitation sorts as the wrapper does, not as the thesis' neighbour code"),
    ("tools/thesis_minigrid_imitation.py", "objects.append([t, c, st, b, a])", "objects.append([t, c, st, a, b])",
     "the rebuilt wrapper reads MiniGrid's image as [x][y], not as the thesis' wrapper does"),
    ("src/report/json_text.cpp", "if (spec.render) j[\"render\"]", "if (false && spec.render) j[\"render\"]",
     "reports drop the spec's render block"),
    ("src/report/report_reader.cpp", "{\"constraints\", \"forbid\", \"render\"}", "{\"constraints\", \"forbid\"}",
     "render without --spec ignores the report's render block"),
    ("examples/ci-regression/check.sh", "[ $status -eq 3 ] || exit $status; }", "[ $status -eq 3 ] || exit 1; }",
     "the CI check reads rrcf's own failure as a regression"),
    # decision margins
    ("src/policy/decision_margin.cpp", "if (tied && scores[a] == scores[c]) tied->push_back",
     "if (tied && scores[a] >= scores[c] - 1e-3f) tied->push_back", "near ties reported as exact ties"),
    ("src/policy/decision_margin.cpp", "best_other = std::max(best_other, scores[a]);",
     "best_other = std::max(best_other, scores[a]) * 0 + scores[a];", "the margin against the last other action, not the best"),
    ("src/policy/onnx/onnx_policy.cpp", "std::copy_n(t.data.data() + i * rows.stride + rows.offset, actions_,",
     "std::copy_n(t.data.data() + i * rows.stride, actions_,", "a joint network's scores read from the first agent's block"),
    ("src/report/report_reader.cpp", "if (out.margin < 0) m->fail(", "if (out.margin < -1) m->fail(",
     "a negative margin accepted"),
    ("src/report/report_reader.cpp", "if ((out.margin == 0) != !out.tied.empty())", "if (false)",
     "a tie with a margin above 0 accepted"),
    ("src/verify/verify.cpp", "if (m->margin != r_.margin->margin || m->tied != r_.margin->tied)",
     "if (m->tied != r_.margin->tied)", "verify accepts a wrong margin"),
    ("src/report/json_report.cpp", "{\"tied_with\", in_.margin ? tied_labels() : Json(nullptr)}",
     "{\"tied_with\", in_.margin ? Json::array() : Json(nullptr)}", "reports drop the tied actions"),
    ("src/policy/clear_winner.cpp", "if (score[a] == score[best] ||", "if (false ||",
     "--min-margin: an exact tie counts as a clear win at margin 0"),
    ("src/policy/clear_winner.cpp", "static_cast<double>(score[best]) - static_cast<double>(score[a]) < min_margin_)",
     "static_cast<double>(score[best]) - static_cast<double>(score[a]) <= min_margin_)",
     "--min-margin: a state winning by exactly M refused"),
    ("src/policy/clear_winner.cpp", "return static_cast<ActionId>(actions_);\n", "return static_cast<ActionId>(best);\n",
     "--min-margin ignored: unclear states keep their argmax"),
    ("src/report/report_reader.cpp", "    check_spec_section(spec, r);\n", "",
     "a report made with another spec's actions read against the wrong labels"),
    ("src/policy/decision_margin.cpp", "    const std::size_t actions = scored_actions(spec);\n    if (actions < 2 || !has_margin",
     "    const std::size_t actions = spec.actions.size();\n    if (actions < 2 || !has_margin",
     "a no-clear-winner seed given a margin against a score it has not"),
    # margins per state in the atlas
    ("src/report/atlas_files.cpp", "margin_file_->write(margin_at_ + (first + i) * sizeof(double)",
     "margin_file_->write(margin_at_ + i * sizeof(double)", "every chunk's margins written over the first's"),
    ("src/report/atlas_files.cpp", "if (actions[i + k] >= 0 && !std::isnan(out[k])) {", "if (actions[i + k] >= 0) {",
     "no-clear-winner states counted as having a margin"),
    ("src/report/atlas_files.cpp", "margin_counts_.tied += out[k] == 0;", "margin_counts_.tied += out[k] < 0;",
     "exact ties not counted"),
    ("src/policy/decision_margin.cpp", "margin_of(&scores[actions * row++], actions, chosen[i], nullptr)",
     "margin_of(&scores[actions * i], actions, chosen[i], nullptr)", "a batch's margins read from the wrong rows"),
    ("src/policy/decision_margin.cpp", ": std::numeric_limits<double>::quiet_NaN();", ": 0.0;",
     "a state without a margin given margin 0 (a tie)"),
    ("src/core/region_fill.cpp",
     "if (distance_from_seed(s) == nearest && !(opt_.validity && !opt_.validity->valid(s))) ties.push_back(s);",
     "if (distance_from_seed(s) == nearest) ties.push_back(s);", "ties found again include forbidden states"),
    ("src/batch/checkpoint.cpp", "[](const Json& j, SearchClaims& c) { c.nearest_invalid = json_optional<Distance>(j); }},",
     "[](const Json& j, SearchClaims& c) { c.nearest_invalid = std::nullopt; (void)j; }},",
     "a checkpoint forgets the nearest invalid state (constraints)"),
    ("src/util/output.cpp", "if (!failure && ::fsync(fd) != 0) failure = errno;", "",
     "an output renamed into place unsynced"),
    ("src/report/atlas_files.cpp", "const int synced = ::fsync(fd_) != 0 ? errno : 0, closed",
     "const int synced = 0, closed", "the atlas' files renamed into place unsynced"),
    # atlas shards and their merge
    ("src/report/atlas_shard.cpp", "return k * q + (k > longer_from ? k - longer_from : 0);", "return k * q;",
     "the remainder's states in no shard"),
    ("src/report/atlas_shard.cpp", "if (files::sha256_of_bytes(bytes) != file.at(\"sha256\").string())",
     "if (false)", "a shard's damaged actions believed"),
    ("src/report/atlas_shard.cpp", "if (a < -1 || a >= static_cast<std::int64_t>(spec.actions.size()))",
     "if (a < -1)", "a shard's action outside the spec's believed"),
    ("src/batch/atlas_merge.cpp", "        if (const auto [at, fresh] = seen.emplace(s.index, i); !fresh)",
     "        if (const auto [at, fresh] = seen.emplace(s.index, i); false)", "a shard given twice merged"),
    ("src/batch/atlas_merge.cpp", "s.policy.sha256 != first.policy.sha256 ||", "",
     "shards of two versions of one policy file merged"),
    ("src/batch/atlas_merge.cpp", "if (valid != (a >= 0))", "if (false)",
     "a state the spec allows merged without an action"),
    ("src/batch/atlas_merge.cpp", "if (!validity || validity->valid(at)) states.push_back(at);",
     "states.push_back(at);", "a shard asks the policy about states the spec rules out"),
    # the Python package
    ("python/src/rrcf_python.cpp", "if (nb::len(answer) != actions.size())", "if (nb::len(answer) < actions.size())",
     "a callable's extra actions ignored"),
    ("python/src/rrcf_python.cpp", "            raised.emplace(e);\n", "",
     "a callable's exception turned into rrcf.Error"),
    ("python/src/rrcf_python.cpp", "actions[i] = checked(id, states[i]);", "actions[i] = static_cast<ActionId>(id);",
     "an out-of-range action in a NumPy answer accepted"),
    ("python/src/rrcf_python.cpp", "f.search.targets.push_back(v);", "f.search.targets = {v};",
     "target=[A, B] keeps only the last"),
    ("python/src/rrcf_python.cpp", "if (used == 0 || used != v.size())", "if (used == 0)",
     "time_limit='2s' read as 2"),
    ("python/src/rrcf_python.cpp", "            if (g_sigint.load()) PyErr_SetNone(PyExc_KeyboardInterrupt);\n", "",
     "a callable asked on after Ctrl-C"),
    ("python/src/rrcf_python.cpp", "    o.interrupt = interrupt.flag();\n    LoadedPolicy p = load(spec, policy, popt, f.policy.policy_format);\n    return",
     "    LoadedPolicy p = load(spec, policy, popt, f.policy.policy_format);\n    return",
     "Ctrl-C not seen by explain's search"),
    ("python/src/rrcf_python.cpp", "        sigaction(SIGINT, &before_, nullptr);\n", "",
     "Python's SIGINT handler not put back after a call"),
    ("python/rrcf/__init__.py", "strides = numpy.concatenate([numpy.cumprod(sizes[::-1])[::-1][1:], [1]])",
     "strides = numpy.concatenate([[1], numpy.cumprod(sizes)[:-1]])", "sb3_policy's index with the first factor fastest"),
    ("python/rrcf/__init__.py", "return out.argmax(dim=-1).cpu().numpy()", "return out.argmin(dim=-1).cpu().numpy()",
     "torch_policy takes the worst action"),
    ("python/rrcf/__init__.py", "return \",\".join(str(state[f]) for f in spec.factors)",
     "return \",\".join(str(v) for v in state.values())", "a dict state read in its own key order"),
    # the native evaluator and the dense graph it runs
    ("src/policy/onnx/native_backend.cpp", "v = v < 0 ? s.alpha * v : v;", "v = v < 0 ? v : v;",
     "LeakyRelu's slope ignored"),
    ("src/policy/onnx/native_backend.cpp", "for (float& v : x) v = 1.0f / (1.0f + std::exp(-v));",
     "for (float& v : x) v = 1.0f / (1.0f + std::exp(v));", "a sigmoid mirrored"),
    ("src/policy/onnx/native_backend.cpp", "s.alpha * y[j] : s.alpha * y[j] + s.beta * s.constant[j];",
     "s.alpha * y[j] : s.alpha * y[j] + s.constant[j];", "Gemm's beta ignored"),
    ("src/policy/onnx/native_backend.cpp", "case Op::subtract_from: each_value(x, s.in, [&](float v, std::size_t j) { return at(j) - v; });",
     "case Op::subtract_from: each_value(x, s.in, [&](float v, std::size_t j) { return v - at(j); });",
     "c - x computed as x - c"),
    ("src/policy/onnx/dense_network.cpp", "static_cast<float>(b.values[transposed ? j * in + i : i * out + j]);",
     "static_cast<float>(b.values[i * out + j]);", "Gemm's transB ignored"),
    ("src/policy/onnx/dense_network.cpp", "{\"Sub\", {Op::subtract, Op::subtract_from}}",
     "{\"Sub\", {Op::subtract, Op::subtract}}", "c - x read as x - c"),
    ("src/policy/onnx/dense_network.cpp", "    if (constant_first && n.op == \"Div\") refuse(n, \"divides a constant by the state\");\n",
     "", "c / x run as x / c"),
    ("src/policy/onnx/dense_network.cpp", "s.alpha = clip_bound(g, n, 1, \"min\", -inf);",
     "s.alpha = clip_bound(g, n, 2, \"min\", -inf);", "Clip's min read from its max"),
    ("src/policy/onnx/dense_network.cpp", "            if (reader == step_readers().end()) refuse(*n, \"is not a dense layer\");\n",
     "            if (reader == step_readers().end()) continue;\n", "an unknown node skipped as if it were not there"),
    ("src/policy/onnx/onnx_policy.cpp", "options.backend == Backend::automatic ? SettingSource::defaulted : SettingSource::flag",
     "SettingSource::defaulted", "a chosen backend reported as the default"),
    ("src/policy/onnx/onnx_policy.cpp", "        if (options.backend != Backend::opencv) r.dense = r.graph;",
     "        r.dense = r.graph;", "--backend opencv runs the native evaluator"),
    ("src/policy/onnx/onnx_model.cpp", "for (std::size_t i = b.size(); i-- > 0;) v = v << 8 | static_cast<unsigned char>(b[i]);",
     "for (std::size_t i = 0; i < b.size(); ++i) v = v << 8 | static_cast<unsigned char>(b[i]);",
     "weights read big-endian"),
    ("src/policy/onnx/native_backend.cpp", "sparse_ok_.push_back(s.op == DenseStep::Op::gemm && finite(s.weights));",
     "sparse_ok_.push_back(s.op == DenseStep::Op::gemm);", "0 * inf skipped by the one-hot product"),
    ("src/policy/onnx/native_backend.cpp", "                if (v == 0.0f) continue;\n",
     "                if (v == 0.0f) break;\n", "the one-hot product stops at its first zero"),
    ("src/policy/process_protocol.cpp", "if (++positions_[j] < space_.factors[j].size) return;",
     "if (++positions_[j] <= space_.factors[j].size) return;", "a request's positions carried one late"),
    ("src/policy/process_protocol.cpp", "if (started_ && s == last_ + 1)", "if (started_ && s > last_)",
     "a jump forward sent as the next state"),
    ("src/util/spelling.cpp", "        if (same_ignoring_case(word, c)) return c;\n", "",
     "a name that differs only in case gets no suggestion"),
    ("src/core/search.cpp", "if (budget && *budget == 0) return OptionsRefusal", "if (budget && *budget == 1) return OptionsRefusal",
     "a budget of one state refused, a budget of none searched"),
    ("apps/rrcf/flags.cpp", "{\"max_expanded\", \"--max-expanded\",", "{\"max-expanded\", \"--max-expanded\",",
     "a refused budget said in the core's words, not the flag's"),
    # bounds on a dense network's outputs
    ("src/policy/onnx/network_bounds.cpp", "        y[j] = {down(v.lo - error), up(v.hi + error)};\n",
     "        y[j] = v;\n", "a product's bounds without its float32 rounding"),
    ("src/policy/onnx/network_bounds.cpp", "    return widened(r, kUnit, kTiny);  // one float32 rounding",
     "    return r;  // one float32 rounding", "an elementwise step's bounds without its float32 rounding"),
    ("src/policy/onnx/network_bounds.cpp", "            lo[j] += p < q ? p : q;",
     "            lo[j] += p;", "a negative weight's interval not swapped"),
    ("src/policy/onnx/network_bounds.cpp", "wins = b == a || outputs[a].lo - margin > outputs[b].hi;",
     "wins = b == a || outputs[a].hi - margin > outputs[b].hi;", "an action certified by its upper bound"),
    ("src/policy/onnx/network_bounds.cpp", "const double zero = x.lo < 0 && x.hi > 0 ? 0 : f(x.lo);",
     "const double zero = f(x.lo);", "LeakyRelu's bounds without the turn at 0"),
    # the bounds engine (certified boxes)
    ("src/core/box_search.cpp", "                if (lo > 0) ranges.push_back({lo - 1, lo - 1});\n",
     "", "a box's lower numeric neighbour never met"),
    ("src/core/box_search.cpp", "                if (hi + 1 < n) ranges.push_back({hi + 1, n - 1});",
     "                if (hi + 1 < n) ranges.push_back({hi + 1, hi + 1});",
     "a categorical box's neighbours only the next value"),
    ("src/core/box_search.cpp", "if (const std::uint64_t down = lo == 0 ? n - 1 : lo - 1; down != ranges[0].first)",
     "if (const std::uint64_t down = lo - 1; down != ranges[0].first)", "a cyclic box's wrap-around neighbour lost"),
    ("src/core/box_search.cpp", "            if (b.hi[i] - b.lo[i] > b.hi[j] - b.lo[j]) j = i;",
     "            if (false) j = i;", "boxes always split across the first factor (a width-1 factor never ends)"),
    ("src/core/box_search.cpp", "            if (!perturbable(space_.factors[j])) b.lo[j] = b.hi[j] = seed_[j];",
     "            if (space_.factors[j].size == 1) b.lo[j] = b.hi[j] = seed_[j];",
     "a frozen factor's other values taken into the region"),
    ("src/core/box_search.cpp", "    for (const Box& b : boxes)\n        if (b == cell) return box_size(cell);",
     "    for (const Box& b : boxes)\n        if (intersects(b, cell)) return box_size(cell);",
     "the boundary's union counted as whole cells"),
    ("src/core/box_search.cpp", "                        if (nodes_[m].action == ex_.seed_action)",
     "                        if (nodes_[m].action != ex_.seed_action)", "the region grown into other actions"),
    ("src/core/box_search.cpp", "    if (opt.validity) return std::string(\"constraints",
     "    if (false) return std::string(\"constraints", "constraints ignored by the bounds engine"),
    ("src/core/box_search.cpp", "            proved_states_ < kTrialStatesPerBound * ex_.stats.boxes_bounded)",
     "            false)", "auto never gives a bounds engine that proves nothing up"),
    ("src/core/box_search.cpp",
     "        ex_.boundary_size = static_cast<std::uint64_t>(std::unique(states.begin(), states.end()) - states.begin());",
     "        ex_.boundary_size = states.size();", "a boundary state met by two shells counted twice"),
    ("src/policy/onnx/native_backend.cpp", "        for (std::size_t i = 0; i < in; ++i) sum += x[r * in + i] * w[i * out + j];",
     "        for (std::size_t i = in; i-- > 0;) sum += x[r * in + i] * w[i * out + j];",
     "a row outside the tiles summed in another order (its bits depend on the batch)"),
    ("src/core/search.cpp", "    if (space.size > kBoundsAutoStates && !bounds_refusal(policy, opt)) return Engine::bounds;",
     "    if (!bounds_refusal(policy, opt)) return Engine::bounds;", "auto takes bounds on small spaces too"),
    ("src/policy/onnx/onnx_policy.cpp", "in[at] = {box.lo[j] == k && box.hi[j] == k ? 1.0 : 0.0,",
     "in[at] = {box.lo[j] == k ? 1.0 : 0.0,", "a one-hot entry's low bound 1 over a range"),
    ("src/policy/clear_winner.cpp", "return inner().box_action(box, std::max(margin, min_margin_));",
     "return inner().box_action(box, margin);", "--min-margin boxes proved without the margin"),
    ("src/report/report_reader.cpp", "        list.fail(std::to_string(total) + \" states in the boxes, region.size says",
     "        if (false) list.fail(std::to_string(total) + \" states in the boxes, region.size says",
     "a report's boxes believed whatever their total"),
    ("src/verify/verify.cpp", "        if (adjacent && r_.region_boxes && !next_to_boxes(c.state)) fail(",
     "        if (false && adjacent && r_.region_boxes && !next_to_boxes(c.state)) fail(",
     "verify takes a boundary state's adjacency to the boxes on trust"),
    ("src/verify/verify.cpp", "            if (policy_.box_action(b, 0) == r_.seed_action) continue;",
     "            continue;", "verify trusts a report's boxes"),
    # tables 64 states at a time
    ("src/core/region_fill.cpp", "const std::uint64_t same = states & seed_action_bits;",
     "const std::uint64_t same = seed_action_bits;", "a word's states taken into the region unoffered"),
    ("src/core/region_fill.cpp", "        if (states & ~same) ask_each(w, states & ~same, out);\n", "",
     "a word's boundary states never asked"),
    ("src/core/region_fill.cpp", "        out.asked += static_cast<std::uint64_t>(std::popcount(same));\n", "",
     "states answered by a word not counted as asked"),
    ("src/core/region_fill.cpp", "carry = v < n ? 0 : v / n;", "carry = v <= n ? 0 : v / n;",
     "a boundary state's distance without the carry at a factor's end"),
    ("src/policy/word_mask.hpp", "mask |= static_cast<std::uint64_t>(bits & 0xffff) << (16 * k);",
     "mask |= static_cast<std::uint64_t>(bits & 0xffff) << (8 * k);", "a byte table's word mask misplaced"),
    ("src/policy/npy_policy.cpp", "std::min<StateIndex>(64, space_.size - word * 64));\n        const unsigned char* at",
     "std::min<StateIndex>(64, space_.size));\n        const unsigned char* at", "the last word read past the table"),
    ("src/policy/cached_policy.cpp", "mask = equal_mask(dense_answers_.data() + word * 64, n, action);",
     "mask = equal_mask(dense_answers_.data() + word * 63, n, action);", "a materialized network's words misread"),
    ("src/verify/verify.cpp", "    options.backend = Backend::opencv;\n", "",
     "a report of an older writer verified on the native evaluator"),
    ("src/batch/batch_files.cpp",
     "if (a.backend.value_or(Backend::opencv) != b.backend.value_or(Backend::opencv) && (a.backend || b.backend))",
     "if (false)", "a batch resumed on another network runtime"),
]


# --fast: the ctest entries besides the unit tests (rrcf_tests, always run) that
# exercise each part of the tree; the first matching prefix wins, and a file no
# prefix matches runs every entry.
LAYER_TESTS = [  # the first prefix that matches a mutant's file
    ("src/policy/decision_margin.cpp", ["cli_decision_margins", "cli_min_margin", "cli_verify", "python_package"]),
    ("src/report/atlas_files.cpp", ["cli_atlas", "cli_bad_inputs", "cli_hostile", "cli_decision_margins",
                                    "cli_min_margin", "cli_compare", "python_package"]),
    ("src/report/atlas_shard.cpp", ["cli_atlas", "cli_bad_inputs"]),
    ("src/batch/atlas_merge.cpp", ["cli_atlas", "cli_bad_inputs"]),
    ("src/core/", ["cli_end_to_end", "cli_atlas", "cli_constraints_targets", "conformance_taxi_reference"]),
    ("include/rrcf/space.hpp", ["cli_end_to_end", "cli_atlas", "cli_constraints_targets"]),
    ("src/spec/", ["cli_end_to_end", "cli_constraints_targets", "cli_bad_inputs", "fuzz_corpus_replay"]),
    ("src/policy/onnx/", ["cli_backends", "cli_backends_reference", "cli_end_to_end", "cli_decision_margins",
                          "cli_bad_inputs", "fuzz_corpus_replay"]),
    ("src/policy/", ["cli_end_to_end", "cli_policies", "cli_bad_inputs", "fuzz_corpus_replay"]),
    ("src/report/", ["cli_end_to_end", "cli_atlas", "cli_verify", "cli_bad_inputs", "cli_first_hour", "cli_render"]),
    ("src/batch/", ["cli_batch_merge_diff", "cli_bad_inputs", "fuzz_corpus_replay", "cli_backends"]),
    ("src/verify/", ["cli_verify", "cli_backends"]),
    ("src/render/", ["cli_render", "cli_first_hour", "cli_atlas", "cli_compare"]),
    ("tools/sb3_to_onnx.py", ["cli_sb3_converter", "cli_sb3_converter_spec", "cli_sb3_converter_hostile",
                              "cli_sb3_reference_models", "cli_thesis_minigrid_model"]),
    ("tools/gym_spec.py", ["cli_gymnasium_spec", "cli_gymnasium_grid_worlds"]),
    ("tools/thesis_minigrid_imitation.py", ["cli_thesis_minigrid_imitation", "cli_thesis_minigrid_model"]),
    ("apps/rrcf/cmd_check.cpp", ["cli_policies", "cli_thesis_minigrid_model"]),
    ("examples/ci-regression/", ["cli_ci_regression_update"]),
    ("python/rrcf/gym_spec.py", ["cli_gymnasium_spec", "cli_gymnasium_grid_worlds", "python_package"]),
    ("python/", ["python_package"]),
]


def run(cmd, cwd, timeout, env=None):
    try:
        return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env).returncode
    except subprocess.TimeoutExpired:
        return -1


def stale(tree, mutants=None):
    """The mutants whose snippet does not occur exactly once in `tree`, as messages."""
    found = []
    for path, original, _, what in mutants or MUTANTS:
        full = os.path.join(tree, path)
        count = open(full).read().count(original) if os.path.isfile(full) else 0
        if count != 1:
            where = "is missing" if not os.path.isfile(full) else f"holds its snippet {count} times"
            found.append(f"{path} {where}: mutant '{what}'")
    return found


def layer_entries(path):
    return next((entries for prefix, entries in LAYER_TESTS if path.startswith(prefix)), None)


def passes(path, build, tree, jobs, env, fast):
    """Whether the tests pass on the mutated, rebuilt tree."""
    entries = layer_entries(path) if fast else None
    if entries is None:
        return run(["ctest", "--test-dir", build, "-j", jobs, "--stop-on-failure"], tree, 1800, env) == 0
    unit = os.path.join(build, "tests", "rrcf_tests")
    if run([unit], tree, 1800, env) != 0:
        return False
    regex = "^(" + "|".join(re.escape(e) for e in entries) + ")$"
    return run(["ctest", "--test-dir", build, "-j", jobs, "--stop-on-failure", "-R", regex], tree, 1800, env) == 0


def copy_tree(src, tree):
    files = subprocess.run(["git", "ls-files"], cwd=src, capture_output=True, text=True, check=True).stdout.split()
    for f in files:  # the scratch copy: tracked files only, refreshed each run
        target = os.path.join(tree, f)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        if not os.path.exists(target) or open(target, "rb").read() != open(os.path.join(src, f), "rb").read():
            # copy, not copy2: a changed file gets a new time, or make may keep an object built after it changed
            shutil.copy(os.path.join(src, f), target)
    venv, link = os.path.join(src, ".venv"), os.path.join(tree, ".venv")
    if os.path.isdir(venv) and not os.path.lexists(link):  # the registry packages' tests run in the copy too
        os.symlink(venv, link)


def main():
    args = sys.argv[1:]
    src = os.path.abspath(next((a for i, a in enumerate(args)
                                if not a.startswith("--") and (i == 0 or args[i - 1] != "--only")), "."))
    if "--check" in args:
        problems = stale(src)
        for p in problems:
            print("mutate: stale:", p, "(update its row in tools/mutate.py)")
        print(f"{len(MUTANTS) - len(problems)} of {len(MUTANTS)} mutants apply exactly once")
        sys.exit(1 if problems else 0)
    only = args[args.index("--only") + 1] if "--only" in args else None
    fast = "--fast" in args or os.environ.get("FAST") == "1"
    if stale(src):
        sys.exit("mutate: " + "; ".join(stale(src)) + " (run tools/mutate.py --check)")
    work = os.path.join(src, "build-mutate")
    tree, build = os.path.join(work, "tree"), os.path.join(work, "build")
    copy_tree(src, tree)
    env = dict(os.environ, RRCF_SHARED=os.path.abspath(os.path.join(src, "..", "shared")))
    jobs = str(os.cpu_count() or 2)
    if run(["cmake", "-S", tree, "-B", build, "-DCMAKE_BUILD_TYPE=Release"], tree, 600) != 0 or \
            run(["cmake", "--build", build, "-j", jobs], tree, 3600) != 0:
        sys.exit("mutate: the unmutated tree does not build")
    if run(["ctest", "--test-dir", build, "-j", jobs], tree, 1800, env) != 0:
        sys.exit("mutate: the unmutated tree fails its tests")
    killed, survivors, lines = 0, [], []
    wanted = only.split("|") if only else []
    chosen = [m for m in MUTANTS if not wanted or any(w in m[0] or w in m[3] for w in wanted)]
    for i, (path, original, mutant, what) in enumerate(chosen, 1):
        full = os.path.join(tree, path)
        text = open(full).read()
        started = time.time()
        open(full, "w").write(text.replace(original, mutant))
        try:
            built = run(["cmake", "--build", build, "-j", jobs], tree, 1800) == 0
            passed = built and passes(path, build, tree, jobs, env, fast)
        finally:
            open(full, "w").write(text)
        status = "survived" if passed else "killed" if built else "killed (does not build)"
        killed += not passed
        if passed:
            survivors.append(f"{path}: {what}")
        line = f"{i:2}/{len(chosen)} {status:8} {path}: {what} ({time.time() - started:.0f} s)"
        lines.append(line)
        print(line, flush=True)
    run(["cmake", "--build", build, "-j", jobs], tree, 1800)  # leave the scratch build unmutated
    summary = f"{killed}/{len(chosen)} mutants killed ({100 * killed / max(len(chosen), 1):.0f}%)" + \
        (" (--fast: unit tests and each layer's entries)" if fast else "")
    print(summary)
    for s in survivors:
        print("survivor:", s)
    with open(os.path.join(work, "result.md"), "w") as f:
        f.write("# make mutate\n\n" + summary + "\n\n" + "\n".join(f"- {l}" for l in lines) + "\n")
    sys.exit(0 if killed >= 0.9 * len(chosen) else 1)


if __name__ == "__main__":
    main()
