// rrcf compare: several policies explained side by side, per seed and over the
// whole space (docs/atlas.md).

#include <filesystem>
#include <iostream>
#include <set>

#include "command.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "rrcf/atlas.hpp"
#include "rrcf/comparison.hpp"
#include "rrcf/report.hpp"
#include "rrcf/seeds.hpp"
#include "rrcf/state.hpp"

namespace rrcf::cli {

namespace {

class Compare final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("--spec", spec_path_, "state-space spec (YAML)"));
        require(cmd.add_option("--policy", policy_paths_, "a policy; give two or more, in the order to show them"));
        cmd.add_option("--name", names_, "a policy's name, in --policy order (default: its file name)");
        cmd.add_option("--state", states_, "a seed state; repeatable");
        cmd.add_option("--seeds", seeds_, "a seed list, as for rrcf batch (or all)");
        cmd.add_flag("--all", all_, "also compare over every valid state, from one atlas per policy");
        cmd.add_option("--format", format_,
                       name_bars<ComparisonFormat>() + " (default: text, or from --output's extension)");
        cmd.add_option("--output,-o", output_, "write the comparison to FILE (.txt, .md, .csv, .json)")
            ->check(kFileName);
        cmd.add_option("--render", render_, "also draw every seed under every policy, side by side: out.html, out.svg or out.png")
            ->check(kFileName);
        cmd.add_flag("--overwrite", overwrite_, "replace existing --output and --render files");
        cmd.add_option("--agent", agent_, "Markov games: whose decision");
        cmd.add_option("--batch-size", batch_size_, "states per network call (default 1024)")->check(kCount);
        cmd.add_option("--cf-search", cf_search_, kCfSearchHelp);
        cmd.add_flag("--quiet,-q", quiet_, "no progress line, warnings only");
    }

    bool quiet() const override { return quiet_; }
    bool interruptible() const override { return true; }

    int run() override {
        prepare();
        Comparison c{spec_, policies_, {}, std::nullopt, search_.cf_search};
        std::vector<std::unique_ptr<Policy>> loaded;
        for (const ComparedPolicy& p : policies_) {
            loaded.push_back(with_test_signal(load_policy(spec_, p.file, popt_)));
            check_bounds_engine(*loaded.back(), search_);
        }
        std::vector<std::vector<std::string>> reports(seeds_list_.size());
        for (std::size_t i = 0; i < seeds_list_.size(); ++i) {
            c.seeds.push_back({seeds_list_[i], {}});
            for (std::size_t p = 0; p < loaded.size(); ++p) {
                const Explanation ex = explain(spec_.space, *loaded[p], seeds_list_[i], search_);
                if (ex.stopped) return interrupted();
                c.seeds.back().results.push_back(
                    {ex.seed_action, ex.region_size(), ex.rho, ex.status, ex.metric_minimal, ex.minimal});
                if (!render_.empty()) {
                    const ReportInput in{spec_, policies_[p].file, search_, ex, RegionOutput::list, {}, {}};
                    reports[i].push_back(json_report(in));
                }
            }
        }
        if (all_) {
            c.global = global(loaded);
            if (!c.global) return interrupted();
        }
        if (g_interrupted.load()) return interrupted();
        std::vector<PendingOutput> staged;
        if (!render_.empty()) {
            std::vector<std::string> names;
            for (const ComparedPolicy& p : policies_) names.push_back(p.name);
            staged.emplace_back(render_, overwrite_,
                                render_comparison(picture_format_of(render_, "--render"), spec_, names, reports,
                                                  "--render"));
        }
        const std::string text = write_comparison(format_kind_, c);
        const bool to_stdout = output_.empty() || output_ == "-";
        if (!to_stdout) staged.emplace_back(output_, overwrite_, text);
        commit_all(staged);
        if (to_stdout) std::cout << text << std::flush;
        return 0;
    }

private:
    static int interrupted() {
        std::cerr << "rrcf: error: compare: interrupted; nothing written\n";
        return kExitInterrupted;
    }

    // Every input and output checked before any policy is asked.
    void prepare() {
        spec_ = load_spec(spec_path_);
        if (policy_paths_.size() < 2)
            throw Error("--policy", "compare needs two or more policies", "give --policy twice");
        if (!names_.empty() && names_.size() != policy_paths_.size())
            throw Error(
                "--name",
                std::to_string(names_.size()) + " names for " + std::to_string(policy_paths_.size()) + " policies",
                "give one --name per --policy, or none");
        std::set<std::string> seen;
        for (std::size_t i = 0; i < policy_paths_.size(); ++i) {
            ComparedPolicy p{names_.empty() ? std::filesystem::path(policy_paths_[i]).filename().string() : names_[i],
                             identify_policy_file(policy_paths_[i])};
            if (!seen.insert(p.name).second)
                throw Error("--policy", "two policies are named '" + p.name + "'", "tell them apart with --name");
            policies_.push_back(std::move(p));
        }
        validity_ = make_state_filter(spec_.space, spec_.validity);
        for (const std::string& s : states_) seeds_list_.push_back(valid_seed(parse_state(spec_.space, s, "--state")));
        if (!seeds_.empty()) {
            const std::vector<Seed> list =
                seeds_ == "all" ? all_seeds(spec_.space, validity_.get()) : read_seeds(spec_.space, seeds_);
            for (const Seed& s : list) {
                if (!s.state) throw Error(seeds_, s.line, s.error);
                if (auto why = invalid_reason(spec_.space, spec_.validity, *s.state))
                    throw Error(seeds_, s.line, "the seed state " + *why, "give valid states");
                seeds_list_.push_back(*s.state);
            }
        }
        if (seeds_list_.empty() && !all_)
            throw Error("compare", "nothing to compare", "give --state, --seeds or --all");
        if (all_)
            check_atlas_memory(spec_, atlas_memory_bytes(spec_.space, spec_.actions.size(), policies_.size()),
                               policies_.size(), "--all", "compare seeds instead, with --state or --seeds");
        format_kind_ = comparison_format();
        if (!render_.empty()) picture_format_of(render_, "--render");
        for (const std::string& path : {output_ == "-" ? std::string() : output_, render_})
            if (!path.empty()) check_output_path(path, overwrite_);
        if (!render_.empty() && !output_.empty() && output_ != "-")
            check_distinct_outputs({{"--output", output_}, {"--render", render_}});
        popt_.agent = agent_;
        popt_.batch_size = batch_size_ ? batch_size_ : 1;
        popt_.interrupt = &g_interrupted;
        search_.validity = validity_.get();
        search_.interrupt = &g_interrupted;
        search_.cf_search = parse_named<CfSearch>(cf_search_, "--cf-search");
    }

    StateIndex valid_seed(StateIndex s) const {
        if (auto why = invalid_reason(spec_.space, spec_.validity, s))
            throw Error("--state", "the seed state " + *why, "give a valid state");
        return s;
    }

    // --format, else --output's extension, else text.
    ComparisonFormat comparison_format() const {
        static constexpr std::pair<const char*, ComparisonFormat> kExtensions[] = {{".txt", ComparisonFormat::text},
                                                                                   {".md", ComparisonFormat::markdown},
                                                                                   {".csv", ComparisonFormat::csv},
                                                                                   {".json", ComparisonFormat::json}};
        return output_format<ComparisonFormat>(format_, output_, kExtensions, "a comparison's")
            .value_or(ComparisonFormat::text);
    }

    // nullopt when interrupted (an interrupted atlas is incomplete).
    std::optional<GlobalComparison> global(std::vector<std::unique_ptr<Policy>>& loaded) {
        std::vector<Atlas> atlases;
        ProgressLine progress(quiet_);
        for (std::size_t p = 0; p < loaded.size(); ++p) {
            AtlasOptions o;
            o.validity = validity_.get();
            o.batch_size = popt_.batch_size;
            o.interrupt = &g_interrupted;
            const std::string what = policies_[p].name;
            if (progress.on())
                o.progress = [&](const char* phase, std::uint64_t done, std::uint64_t total, const char* unit) {
                    progress.states(what + ": " + phase, done, total, "", unit);
                };
            try {
                atlases.push_back(compute_atlas(spec_.space, *loaded[p], o));
            } catch (const std::invalid_argument& e) {
                throw Error(spec_.path, e.what(), "compare seeds instead (--state, --seeds)");
            }
            if (atlases.back().interrupted) return std::nullopt;
        }
        std::vector<const Atlas*> pointers;
        for (const Atlas& a : atlases) pointers.push_back(&a);
        return compare_atlases(pointers);
    }

    std::string spec_path_, seeds_, format_, output_, render_, agent_, cf_search_ = "region";
    std::vector<std::string> policy_paths_, names_, states_;
    std::size_t batch_size_ = 1024;
    bool all_ = false, overwrite_ = false, quiet_ = false;

    Spec spec_;
    std::vector<ComparedPolicy> policies_;
    std::unique_ptr<StateFilter> validity_;
    std::vector<StateIndex> seeds_list_;
    ComparisonFormat format_kind_ = ComparisonFormat::text;
    PolicyOptions popt_;
    SearchOptions search_;
};

}  // namespace

std::unique_ptr<Command> make_compare() { return std::make_unique<Compare>(); }

}  // namespace rrcf::cli
