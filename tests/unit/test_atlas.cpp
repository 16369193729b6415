// The atlas against explain, state by state: on random small spaces (every
// factor kind, weights, every metric, frozen factors) with and without
// constraints, its labels induce exactly explain's region of every valid state,
// and rho and the nearest state equal explain's (--cf-search ball under
// constraints, where the region's rho may differ from the metric one).
#include <unistd.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include "core/slab_plan.hpp"
#include "helpers.hpp"
#include "random_case.hpp"
#include "random_validity.hpp"
#include "report/npy_writer.hpp"
#include "rrcf/atlas.hpp"
#include "rrcf/atlas_files.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/validity.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

// A transform budget that splits `space` into slabs where a split exists (the
// slabs and a column of every slab within it: about the square root of the
// states, in cells of 16 bytes); `variant` varies the blocks of columns.
std::uint64_t split_budget(const Space& space, int variant) {
    const auto root = static_cast<std::uint64_t>(std::ceil(std::sqrt(static_cast<double>(space.size))));
    return 16 * (root + static_cast<std::uint64_t>(variant % 5) * root / 2);
}
bool splits(const Space& space, std::uint64_t budget) { return plan_slabs(space, 16, budget).slabs > 1; }

void require_atlas_is_explain(const Case& c, const StateFilter* validity, unsigned jobs, std::uint64_t slab_bytes = 0) {
    FunctionPolicy policy([&](StateIndex s) { return c.actions[s]; });
    AtlasOptions ao;
    ao.validity = validity;
    ao.jobs = jobs;
    ao.batch_size = 7;
    ao.slab_bytes = slab_bytes;
    const Atlas atlas = compute_atlas(c.space, policy, ao);
    REQUIRE(!atlas.interrupted);
    std::uint64_t valid = 0;
    for (StateIndex s = 0; s < c.space.size; ++s) {
        const bool ok = !validity || validity->valid(s);
        INFO("state " << s);
        if (!ok) {
            REQUIRE(atlas.action[s] == -1);
            REQUIRE(atlas.region[s] == Atlas::kNone);
            REQUIRE(atlas.rho[s] == Atlas::kNone);
            continue;
        }
        ++valid;
        REQUIRE(atlas.action[s] == c.actions[s]);
        SearchOptions o;
        o.validity = validity;
        o.cf_search = validity ? CfSearch::ball : CfSearch::region;
        FunctionPolicy p([&](StateIndex t) { return c.actions[t]; });
        const Explanation ex = explain(c.space, p, s, o);
        std::set<StateIndex> labelled;
        for (StateIndex t = 0; t < c.space.size; ++t)
            if (atlas.region[t] == atlas.region[s]) labelled.insert(t);
        REQUIRE(labelled == states_of(ex.region));
        const AtlasRegion& r = atlas.regions[atlas.region[s]];
        REQUIRE(r.size == labelled.size());
        REQUIRE(r.representative == *labelled.begin());
        REQUIRE(r.action == c.actions[s]);
        if (ex.status == CounterfactualStatus::proven_absent) {
            REQUIRE(atlas.rho[s] == Atlas::kNone);
            REQUIRE(atlas.nearest[s] == Atlas::kNone);
        } else {
            REQUIRE(ex.status == CounterfactualStatus::found);
            REQUIRE(atlas.rho[s] == *ex.rho);
            REQUIRE(atlas.nearest[s] == *states_of(ex.minimal).begin());
        }
    }
    REQUIRE(atlas.valid_states == valid);
    std::uint64_t total = 0;
    for (const AtlasRegion& r : atlas.regions) {
        total += r.size;
        REQUIRE(atlas.region[r.representative] == static_cast<std::uint32_t>(&r - atlas.regions.data()));
    }
    REQUIRE(total == valid);
}

void check_large_atlas(const Space& sp, std::mt19937_64& rng) {
    const std::vector<ActionId> actions = blobby_actions(sp, rng, 4, 12, 1, 2);
    FunctionPolicy policy([&](StateIndex s) { return actions[s]; });
    AtlasOptions one, two;
    two.jobs = 2;
    const Atlas atlas = compute_atlas(sp, policy, one), parallel = compute_atlas(sp, policy, two);
    REQUIRE(parallel.region == atlas.region);
    REQUIRE(parallel.rho == atlas.rho);
    REQUIRE(parallel.nearest == atlas.nearest);
    std::vector<StateIndex> samples = {0, sp.size - 1};
    for (StateIndex edge = StateIndex{1} << 18; edge < sp.size; edge += StateIndex{1} << 18)
        for (StateIndex s = edge - 3; s < edge + 3; ++s) samples.push_back(s);
    for (int i = 0; i < 6; ++i) samples.push_back(std::uniform_int_distribution<StateIndex>(0, sp.size - 1)(rng));
    for (StateIndex s : samples) {
        INFO("state " << s);
        Distance best = ~Distance{0};
        StateIndex at = 0;
        for (StateIndex t = 0; t < sp.size; ++t)
            if (actions[t] != actions[s] && distance(sp, s, t) < best) best = distance(sp, s, t), at = t;
        REQUIRE(atlas.rho[s] == best);
        REQUIRE(atlas.nearest[s] == at);
        std::vector<bool> seen(sp.size);
        std::vector<StateIndex> todo = {s};
        seen[s] = true;
        std::uint64_t size = 0;
        while (!todo.empty()) {
            const StateIndex u = todo.back();
            todo.pop_back();
            ++size;
            REQUIRE(atlas.region[u] == atlas.region[s]);
            for_each_neighbour(sp, u, [&](StateIndex v, std::size_t, std::uint64_t, std::uint64_t) {
                if (!seen[v] && actions[v] == actions[s]) seen[v] = true, todo.push_back(v);
            });
        }
        REQUIRE(atlas.regions[atlas.region[s]].size == size);
    }
}

}  // namespace

// Every other space through the transform's slabs (AtlasOptions::slab_bytes),
// where its factors allow a split.
TEST_CASE("the atlas equals explain for every state of random spaces", "[atlas][crosscheck]") {
    std::mt19937_64 rng(20261214);
    int split = 0;
    for (int iteration = 0; iteration < 300; ++iteration) {
        const Case c = random_case(rng);
        const std::uint64_t budget = iteration % 2 ? split_budget(c.space, iteration / 2) : 0;
        split += splits(c.space, budget);
        INFO("iteration " << iteration << " size " << c.space.size << " slab budget " << budget);
        require_atlas_is_explain(c, nullptr, 1 + iteration / 2 % 2, budget);
    }
    CHECK(split > 50);
}

TEST_CASE("under constraints the atlas equals explain --cf-search ball for every valid state", "[atlas][crosscheck]") {
    std::mt19937_64 rng(1412);
    int n = 0, split = 0;
    for (int iteration = 0; iteration < 400 && n < 300; ++iteration) {
        Case c;
        RandomValidity v;
        if (!constrained_case(rng, c, v)) continue;
        ++n;
        const auto filter = make_state_filter(c.space, v.validity);
        const std::uint64_t budget = n % 2 ? split_budget(c.space, n / 2) : 0;
        split += splits(c.space, budget);
        INFO("iteration " << iteration << " size " << c.space.size << " slab budget " << budget);
        require_atlas_is_explain(c, filter.get(), 1 + n / 2 % 2, budget);
    }
    CHECK(n == 300);
    CHECK(split > 50);
}

// Strides above the transform's block of 256 lines, and not a multiple of it,
// so that lines are swept in full and partial blocks.
TEST_CASE("the atlas equals explain where a factor's stride spans several blocks of lines", "[atlas][crosscheck]") {
    std::mt19937_64 rng(7);
    const std::vector<std::vector<Factor>> shapes = {
        {numeric("a", 0, 2), numeric("b", 0, 269)},                                  // strides 270, 1
        {cyclic("h", 3), categorical("c", {"r", "g"}, 2), numeric("b", 0, 289, 3)},  // 580, 290, 1
        {cyclic("h", 5), numeric("b", 0, 299)}};                                     // 300, 1
    for (const auto& shape : shapes)
        for (int variant = 0; variant < 2; ++variant) {
            Case c;
            c.space = make_space(shape, variant ? Metric::hybrid : Metric::hamming);
            c.actions = blobby_actions(c.space, rng, 3, 4, 3, 5);
            INFO("space of " << c.space.size << " states, variant " << variant);
            require_atlas_is_explain(c, nullptr, 1 + variant);
        }
}

// Action ids up to 254 fit the transform's 8-byte candidates (the empty one's
// code is 255); past it the 10-byte ones are used, with the same answers.
TEST_CASE("the atlas equals explain with actions up to and past what compact candidates hold", "[atlas][crosscheck]") {
    std::mt19937_64 rng(2024);
    for (int iteration = 0; iteration < 40; ++iteration) {
        Case c = random_case(rng);
        const bool wide = iteration % 2 == 0;
        const int actions = wide ? 300 : 255;
        c.actions = blobby_actions(c.space, rng, actions, 40, 3, 10);
        for (StateIndex s = 0; s < c.space.size; s += 5) c.actions[s] = actions - 45 + static_cast<ActionId>(s % 45);
        INFO("iteration " << iteration << " size " << c.space.size);
        REQUIRE(atlas_memory_bytes(c.space, static_cast<std::size_t>(actions)) == c.space.size * (wide ? 22 : 18));
        require_atlas_is_explain(c, nullptr, 1 + iteration / 2 % 2);
    }
}

// Spaces of 54,000 to 307,200 states with a numeric, a categorical and a
// cyclic outermost factor, which splits into four pieces for two jobs; one past
// 2^18 states, where the transform's pages are handed back as rho is read
// (release_front). Sampled states (around each 2^18, and the last) against the
// definitions — rho and the lowest nearest state by a scan of every state, the
// region by a walk of same-action neighbours — and two jobs against one.
TEST_CASE("large atlases equal the definitions", "[atlas][crosscheck]") {
    std::mt19937_64 rng(99);
    const std::vector<Space> spaces = {
        make_space(
            {numeric("a", 0, 63), cyclic("h", 8), categorical("c", {"p", "q", "r", "s"}, 4), numeric("b", 0, 149, 2)},
            Metric::hybrid),
        make_space({categorical("c", {"p", "q", "r", "s", "t", "u"}, 6), cyclic("h", 9), numeric("b", 0, 999)},
                   Metric::hybrid),
        make_space({cyclic("h", 12, 3), numeric("b", 0, 799)}, Metric::manhattan)};
    REQUIRE(spaces[0].size == 307200);
    for (const Space& sp : spaces) {
        INFO("space of " << sp.size << " states");
        check_large_atlas(sp, rng);
    }
}

TEST_CASE("release_front hands back whole pages of the front and keeps the rest", "[atlas]") {
    StateArray<std::uint64_t> a;
    for (std::uint64_t i = 0; i < (1 << 20); ++i) a.push_back(i + 1);
    const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
    const std::size_t count = 300001, released = count * 8 / page * page / 8;  // elements in whole pages
    release_front(a, count);
    for (std::uint64_t i = 0; i < a.size(); ++i) {
        INFO("element " << i);
        REQUIRE(a[i] == (i < released ? 0 : i + 1));
    }
    StateArray<std::uint64_t> small(1000, 7);  // std::allocator's: left alone
    release_front(small, 1000);
    REQUIRE(std::all_of(small.begin(), small.end(), [](std::uint64_t v) { return v == 7; }));
}

TEST_CASE("npy arrays are written whole across chunks, in every width", "[atlas]") {
    for (const auto& [lo, hi] : std::vector<std::pair<std::int64_t, std::int64_t>>{
             {-1, 100}, {-1, 30000}, {-2, 100000}, {-1, std::int64_t{1} << 40}}) {
        const npy::IntType type = npy::smallest_signed(lo, hi);
        const std::uint64_t n = 150001;  // two chunks of 65,536 and a partial one
        const auto value = [&](std::uint64_t i) {
            return i == 0 ? lo : i == n - 1 ? hi : static_cast<std::int64_t>(i % 97) - 1;
        };
        std::string bytes;
        npy::write_ints([&](const char* p, std::size_t k) { bytes.append(p, k); }, type, n, value);
        const std::string head = npy::header(type.descr, n);
        REQUIRE(bytes.size() == head.size() + n * static_cast<std::size_t>(type.bytes));
        REQUIRE(bytes.compare(0, head.size(), head) == 0);
        for (std::uint64_t i = 0; i < n; ++i) {
            std::int64_t v = 0;
            std::memcpy(&v, bytes.data() + head.size() + i * static_cast<std::uint64_t>(type.bytes),
                        static_cast<std::size_t>(type.bytes));
            if (type.bytes < 8) v = (v << (64 - 8 * type.bytes)) >> (64 - 8 * type.bytes);  // sign-extend
            INFO("width " << type.bytes << " element " << i);
            REQUIRE(v == value(i));
        }
    }
}

// Far distances: every weight times K multiplies every distance by K and keeps
// their order, so the atlas is the unscaled one's with rho times K (explain's
// queue, whose layers are distances, is no check here). With K from 2^17 to
// 2^22 the transform's distances come near and past the compact candidates'
// 2^24 - 2, and the wide ones take over.
TEST_CASE("with far distances the atlas is the unscaled one's, rho scaled", "[atlas][crosscheck]") {
    std::mt19937_64 rng(2025);
    int wide = 0;
    for (int iteration = 0; iteration < 120; ++iteration) {
        const Case c = random_case(rng);
        const std::uint64_t K = std::uint64_t{1} << (17 + iteration % 6);
        std::vector<Factor> factors = c.space.factors;
        for (Factor& f : factors) f.weight *= K;
        const Space far = make_space(factors, c.space.metric);
        INFO("iteration " << iteration << " size " << c.space.size << " K " << K);
        FunctionPolicy policy([&](StateIndex s) { return c.actions[s]; });
        AtlasOptions ao;
        ao.jobs = 1 + iteration % 2;
        const Atlas near = compute_atlas(c.space, policy, ao);
        ao.slab_bytes = iteration % 3 ? split_budget(c.space, iteration) : 0;  // the slabs' pass order
        const Atlas scaled = compute_atlas(far, policy, ao);
        REQUIRE(scaled.region == near.region);
        REQUIRE(scaled.nearest == near.nearest);
        for (StateIndex s = 0; s < c.space.size; ++s)
            REQUIRE(scaled.rho[s] == (near.rho[s] == Atlas::kNone ? Atlas::kNone : near.rho[s] * K));
        wide += atlas_memory_bytes(far, 4) == far.size * 22;
    }
    CHECK(wide > 20);
    CHECK(wide < 100);
}

// The order of the passes bounds the distances a pass offers: slabs run the
// inner factor first, so a candidate crosses the whole numeric factor before
// it goes round the heavy cyclic one (17,048,575, past the compact candidates'
// 2^24 - 2, where index order stays at 16,000,000). The transform must pick
// candidates for the order it runs.
TEST_CASE("slabs pick the candidates their pass order needs", "[atlas][crosscheck]") {
    const Space sp = make_space({cyclic("h", 4, 4000000), numeric("x", 0, (1 << 20) - 1)}, Metric::hybrid);
    FunctionPolicy policy([](StateIndex s) { return s == 0 ? 1 : 0; });
    const Atlas whole = compute_atlas(sp, policy, {});
    AtlasOptions o;
    o.slab_bytes = std::uint64_t{32} << 20;                // rrcf atlas': 4 slabs of 2^20 states in compact cells
    REQUIRE(plan_slabs(sp, 16, o.slab_bytes).slabs == 4);  // (which cannot hold the distances: wide ones can)
    const Atlas slabbed = compute_atlas(sp, policy, o);
    std::uint64_t differ = 0;  // counted: Catch2 would print two arrays of 4 Mi values
    for (StateIndex s = 0; s < sp.size; ++s)
        differ += slabbed.rho[s] != whole.rho[s] || slabbed.nearest[s] != whole.nearest[s];
    REQUIRE(differ == 0);
    const StateIndex far_end = 2 * sp.strides[0] + sp.strides[0] - 1;  // h = 2, x = 2^20 - 1
    CHECK(whole.rho[far_end] == 2 * 4000000 + (1 << 20) - 1);
    CHECK(whole.nearest[far_end] == 0);
}

TEST_CASE("an atlas refuses what its arrays cannot hold", "[atlas]") {
    FunctionPolicy constant([](StateIndex) { return 0; });
    const Space wide = make_space({numeric("a", 0, 99999), numeric("b", 0, 99999)}, Metric::hybrid);
    CHECK_THROWS_WITH(compute_atlas(wide, constant, {}), Catch::Contains("an atlas holds at most"));
    Factor far = numeric("x", 0, 9);
    far.weight = std::uint64_t{1} << 31;
    const Space heavy = make_space({far}, Metric::hybrid);
    CHECK_THROWS_WITH(compute_atlas(heavy, constant, {}), Catch::Contains("pass 2^32 - 2"));
    FunctionPolicy many([](StateIndex) { return 40000; });
    const Space small = make_space({numeric("x", 0, 3)}, Metric::hybrid);
    CHECK_THROWS_WITH(compute_atlas(small, many, {}), Catch::Contains("0..32767"));
}

TEST_CASE("the rho histogram counts every valid state's rho, dense and sparse", "[atlas]") {
    constexpr std::uint32_t kNone = Atlas::kNone, kDense = 1u << 20;
    const std::vector<std::uint32_t> rhos = {3,          0,          kDense - 1, 1,          3,     kDense,
                                             kDense + 7, kNone,      1000,       kDense + 7, 12345, kNone,
                                             1,          kDense - 1, kNone - 1,  200000000,  7};
    Atlas a;
    for (std::size_t i = 0; i < rhos.size(); ++i) {
        a.action.push_back(static_cast<std::int16_t>(i % 3));
        a.rho.push_back(rhos[i]);
    }
    a.action.push_back(-1);  // an invalid state, skipped whatever its cell holds
    a.rho.push_back(5);
    std::map<std::uint32_t, std::uint64_t> expected;
    std::uint64_t none = 0;
    for (std::uint32_t r : rhos) r == kNone ? ++none : ++expected[r];
    const RhoHistogram h = rho_histogram(a);
    CHECK(h.none == none);
    CHECK(h.counts == std::vector<std::pair<Distance, std::uint64_t>>(expected.begin(), expected.end()));
    CHECK(rho_histogram(Atlas{}).counts.empty());
}

namespace {

// An AtlasStream into memory that notes what a stream may not see: actions out
// of order, a state's rho twice, a scratch byte read before it was written.
// (Catch2's REQUIRE is for the calling thread: the arena's calls only note.)
class RecordingStream final : public AtlasStream {
public:
    explicit RecordingStream(StateIndex n) : rho_(n, 0), nearest_(n, 0), told_(n, 0) {}
    void actions(StateIndex first, const std::int16_t* action, std::size_t count) override {
        ordered_ = ordered_ && first == action_.size();
        action_.insert(action_.end(), action, action + count);
    }
    void rho(StateIndex first, const std::uint32_t* rho, const std::uint32_t* nearest, std::size_t count) override {
        const std::lock_guard<std::mutex> lock(mutex_);
        for (std::size_t i = 0; i < count; ++i) {
            rho_.at(first + i) = rho[i];
            nearest_.at(first + i) = nearest[i];
            ++told_.at(first + i);
        }
    }
    void write_scratch(std::uint64_t offset, const void* data, std::size_t bytes) override {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (scratch_.size() < offset + bytes) scratch_.resize(offset + bytes), written_.resize(offset + bytes);
        std::memcpy(scratch_.data() + offset, data, bytes);
        std::fill_n(written_.begin() + static_cast<std::ptrdiff_t>(offset), bytes, true);
    }
    void read_scratch(std::uint64_t offset, void* data, std::size_t bytes) override {
        const std::lock_guard<std::mutex> lock(mutex_);
        unwritten_read_ =
            unwritten_read_ || offset + bytes > written_.size() ||
            !std::all_of(written_.begin() + static_cast<std::ptrdiff_t>(offset),
                         written_.begin() + static_cast<std::ptrdiff_t>(offset + bytes), [](bool w) { return w; });
        if (!unwritten_read_) std::memcpy(data, scratch_.data() + offset, bytes);
        read_after_drop_ = read_after_drop_ || dropped_;
    }
    void drop_scratch() override { dropped_ = true; }

    std::vector<std::int16_t> action_;
    std::vector<std::uint32_t> rho_, nearest_;
    std::vector<int> told_;
    std::vector<unsigned char> scratch_;
    bool ordered_ = true, unwritten_read_ = false, dropped_ = false, read_after_drop_ = false;

private:
    std::mutex mutex_;
    std::vector<bool> written_;
};

// Streamed with `actions` (1-byte actions where at most 255) and `budget`
// against kept: the same arrays, every rho told once, the same regions.
void require_streamed_is_kept(const Space& sp, const std::vector<ActionId>& actions, std::size_t n_actions,
                              std::uint64_t budget, unsigned jobs, const StateFilter* validity = nullptr) {
    FunctionPolicy policy([&](StateIndex s) { return actions[s]; });
    AtlasOptions kept_options;
    kept_options.jobs = jobs;
    kept_options.validity = validity;
    const Atlas kept = compute_atlas(sp, policy, kept_options);
    RecordingStream stream(sp.size);
    AtlasOptions o = kept_options;
    o.stream = &stream;
    o.slab_bytes = budget;
    o.actions = n_actions;
    const Atlas streamed = compute_atlas(sp, policy, o);
    REQUIRE(stream.ordered_);
    REQUIRE(!stream.unwritten_read_);
    REQUIRE(!stream.read_after_drop_);
    REQUIRE(std::all_of(stream.told_.begin(), stream.told_.end(), [](int n) { return n == 1; }));
    REQUIRE(streamed.action.empty());
    REQUIRE(streamed.rho.empty());
    REQUIRE(std::equal(stream.action_.begin(), stream.action_.end(), kept.action.begin(), kept.action.end()));
    REQUIRE(std::equal(stream.rho_.begin(), stream.rho_.end(), kept.rho.begin(), kept.rho.end()));
    REQUIRE(std::equal(stream.nearest_.begin(), stream.nearest_.end(), kept.nearest.begin(), kept.nearest.end()));
    REQUIRE(streamed.region == kept.region);
    REQUIRE(streamed.regions.size() == kept.regions.size());
    for (std::size_t r = 0; r < kept.regions.size(); ++r) {
        REQUIRE(streamed.regions[r].representative == kept.regions[r].representative);
        REQUIRE(streamed.regions[r].action == kept.regions[r].action);
        REQUIRE(streamed.regions[r].size == kept.regions[r].size);
        REQUIRE(!streamed.regions[r].min_rho);  // the stream saw rho, not the atlas
    }
    const std::uint64_t cell = *std::max_element(actions.begin(), actions.end()) > 254 ? 20 : 16;  // wide candidates
    const bool scratched = plan_slabs(sp, cell, budget).slabs > 1;
    REQUIRE(stream.scratch_.empty() != scratched);
    REQUIRE(stream.dropped_ == scratched);
}

}  // namespace

// Random spaces with 1-byte actions (up to 255: the spec's count given) and
// 2-byte ones (300, or no count), one slab and several, with and without
// constraints (invalid states); and a space of 307,200 states split into
// slabs for two jobs.
TEST_CASE("a streamed atlas streams the kept one's arrays, slab by slab", "[atlas][crosscheck]") {
    std::mt19937_64 rng(1213);
    int split = 0;
    for (int iteration = 0; iteration < 120; ++iteration) {
        Case c = random_case(rng);
        const std::size_t n_actions = iteration % 3 == 0 ? 255 : iteration % 3 == 1 ? 300 : 0;
        if (n_actions) c.actions = blobby_actions(c.space, rng, static_cast<int>(n_actions), 20, 3, 10);
        const std::uint64_t budget = iteration % 4 == 3 ? 0 : split_budget(c.space, iteration);
        split += splits(c.space, budget);
        INFO("iteration " << iteration << " size " << c.space.size << " actions " << n_actions << " budget " << budget);
        require_streamed_is_kept(c.space, c.actions, n_actions, budget, 1 + iteration % 2);
    }
    CHECK(split > 40);
    int constrained = 0;
    for (int iteration = 0; iteration < 200 && constrained < 60; ++iteration) {
        Case c;
        RandomValidity v;
        if (!constrained_case(rng, c, v)) continue;
        const auto filter = make_state_filter(c.space, v.validity);
        const std::uint64_t budget = split_budget(c.space, constrained);
        split += splits(c.space, budget);
        INFO("constrained " << constrained << " size " << c.space.size << " budget " << budget);
        require_streamed_is_kept(c.space, c.actions, constrained % 2 ? 255 : 0, budget, 1 + constrained % 2,
                                 filter.get());
        ++constrained;
    }
    CHECK(constrained == 60);
    const Space large = make_space(
        {numeric("a", 0, 63), cyclic("h", 8), categorical("c", {"p", "q", "r", "s"}, 4), numeric("b", 0, 149, 2)},
        Metric::hybrid);
    const std::vector<ActionId> actions = blobby_actions(large, rng, 4, 12, 1, 2);
    for (const std::uint64_t budget : {std::uint64_t{1} << 16, std::uint64_t{1} << 18}) {
        INFO("large space, budget " << budget);
        REQUIRE(splits(large, budget));
        require_streamed_is_kept(large, actions, 4, budget, 2);
    }
}

TEST_CASE("a streamed atlas answers actions in the width it holds them", "[atlas]") {
    const Space sp = make_space({numeric("x", 0, 3)}, Metric::hybrid);
    FunctionPolicy answers_255([](StateIndex) { return 255; });
    RecordingStream stream(sp.size);
    AtlasOptions o;
    o.stream = &stream;
    o.actions = 255;  // 1-byte actions: 255 is not one of them
    CHECK_THROWS_WITH(compute_atlas(sp, answers_255, o), Catch::Contains("0..254"));
    o.actions = 256;  // 2-byte actions
    RecordingStream wide(sp.size);
    o.stream = &wide;
    CHECK(compute_atlas(sp, answers_255, o).regions.size() == 1);
    CHECK(wide.action_ == std::vector<std::int16_t>(4, 255));
}

namespace {

std::map<std::string, std::string> files_in(const std::string& dir) {
    std::map<std::string, std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        std::ifstream in(e.path(), std::ios::binary);
        files[e.path().filename().string()] = std::string(std::istreambuf_iterator<char>(in), {});
    }
    return files;
}

}  // namespace

// rrcf atlas streams its files unless --render keeps the arrays: both ways
// must give the same bytes, through the transform's scratch file too, with one
// job and two, with and without constraints (invalid states).
TEST_CASE("a streamed atlas directory holds the kept one's bytes", "[atlas]") {
    const PolicyFile file = identify_policy_file(std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/optimal.csv");
    const std::string root = temp_dir();
    std::mt19937_64 rng(5);
    for (const char* name : {"taxi-v3.yaml", "taxi-v3-valid.yaml"}) {
        const Spec spec = load_spec(std::string(RRCF_SOURCE_DIR) + "/configs/" + name);
        const auto validity = make_state_filter(spec.space, spec.validity);
        const std::vector<ActionId> actions = blobby_actions(spec.space, rng, 6, 30, 3, 5);
        FunctionPolicy policy([&](StateIndex s) { return actions[s]; });
        AtlasOptions kept_options;
        kept_options.validity = validity.get();
        const Atlas kept = compute_atlas(spec.space, policy, kept_options);
        const std::string kept_dir = root + "/kept-" + name;
        write_atlas_dir(kept_dir, {spec, file, {}, kept}, false);
        for (const std::uint64_t budget : {std::uint64_t{0}, std::uint64_t{800}})
            for (const unsigned jobs : {1u, 2u}) {
                INFO(name << ", budget " << budget << ", jobs " << jobs);
                REQUIRE(splits(spec.space, budget) == (budget > 0));
                const std::string dir = root + "/streamed";
                const Atlas streamed = write_streamed_atlas_dir(dir, {spec, file, {}}, false, [&](AtlasStream& stream) {
                    AtlasOptions o = kept_options;
                    o.stream = &stream;
                    o.slab_bytes = budget;
                    o.jobs = jobs;
                    o.actions = spec.actions.size();
                    return compute_atlas(spec.space, policy, o);
                });
                REQUIRE(!streamed.interrupted);
                REQUIRE(files_in(dir) == files_in(kept_dir));  // no scratch left either
                REQUIRE(files_in(dir).size() == 6);
                for (std::size_t r = 0; r < kept.regions.size(); ++r)
                    REQUIRE(streamed.regions[r].min_rho == kept.regions[r].min_rho);
                std::filesystem::remove_all(dir);
            }
    }
    std::filesystem::remove_all(root);
}

namespace {

// Passes everything on to `to`, and throws what a full disk throws at the
// `fail_at`-th scratch write (from whichever thread makes it).
class FailingStream final : public AtlasStream {
public:
    FailingStream(AtlasStream& to, int fail_at) : to_(to), left_(fail_at) {}
    void actions(StateIndex f, const std::int16_t* a, std::size_t n) override { to_.actions(f, a, n); }
    void rho(StateIndex f, const std::uint32_t* r, const std::uint32_t* n, std::size_t c) override {
        to_.rho(f, r, n, c);
    }
    void write_scratch(std::uint64_t offset, const void* data, std::size_t bytes) override {
        if (--left_ == 0) throw OutputError("DIR", "cannot write: No space left on device");
        to_.write_scratch(offset, data, bytes);
    }
    void read_scratch(std::uint64_t offset, void* data, std::size_t bytes) override {
        to_.read_scratch(offset, data, bytes);
    }
    void drop_scratch() override { to_.drop_scratch(); }

private:
    AtlasStream& to_;
    std::atomic<int> left_;
};

}  // namespace

// A disk that fills while the transform's threads write their slabs, and an
// interrupt while the policy is asked, at the transform or after the files are
// written: nothing at DIR, nothing beside it.
TEST_CASE("a streamed atlas that fails or is interrupted leaves nothing", "[atlas]") {
    const Spec spec = taxi_spec();
    const PolicyFile file = identify_policy_file(std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/optimal.csv");
    const std::string root = temp_dir(), dir = root + "/atlas";
    std::atomic<bool> stop{false};
    StateIndex stop_at = ~StateIndex{0};
    FunctionPolicy policy([&](StateIndex s) {
        if (s == stop_at) stop = true;
        return static_cast<ActionId>(s % 7 % 6);
    });
    const auto streamed = [&](int fail_at, const std::atomic<bool>* after) {
        return write_streamed_atlas_dir(
            dir, {spec, file, {}}, false,
            [&](AtlasStream& stream) {
                FailingStream failing(stream, fail_at);
                AtlasOptions o;
                o.stream = &failing;
                o.slab_bytes = 800;
                o.jobs = 2;
                o.batch_size = 100;
                o.interrupt = &stop;
                return compute_atlas(spec.space, policy, o);
            },
            after);
    };
    for (const int fail_at : {1, 7, 25}) {  // 25 slabs
        INFO("failing at scratch write " << fail_at);
        CHECK_THROWS_WITH(streamed(fail_at, nullptr), Catch::Contains("No space left"));
        REQUIRE(std::filesystem::is_empty(root));
    }
    for (const StateIndex at : {StateIndex{250}, StateIndex{499}}) {  // while asking; at the transform
        INFO("interrupted at state " << at);
        stop = false;
        stop_at = at;
        CHECK(streamed(0, nullptr).interrupted);
        REQUIRE(std::filesystem::is_empty(root));
    }
    stop = false;
    stop_at = ~StateIndex{0};
    const std::atomic<bool> late{true};  // set once the atlas is computed
    CHECK(streamed(0, &late).interrupted);
    REQUIRE(std::filesystem::is_empty(root));
    CHECK(!streamed(0, nullptr).interrupted);
    CHECK(files_in(dir).size() == 6);
    std::filesystem::remove_all(root);
}

// Blocks of columns whose rows take at least budget / 2^16 bytes (32 compact
// cells of a 32 MiB budget), else one slab; the largest slab that fits.
TEST_CASE("slab plans keep blocks wide enough to read back", "[atlas]") {
    constexpr std::uint64_t kBudget = std::uint64_t{32} << 20;
    const Space narrow = make_space({numeric("a", 0, 999999), numeric("b", 0, 63)}, Metric::hybrid);
    CHECK(plan_slabs(narrow, 16, kBudget).slabs == 1);  // 10^6 slabs of 64: blocks of 2 columns
    const Space wide = make_space({numeric("a", 0, 9999), numeric("b", 0, 99999)}, Metric::hybrid);
    const SlabPlan w = plan_slabs(wide, 16, kBudget);
    CHECK((w.inner == 1 && w.slab == 100000 && w.slabs == 10000 && w.width == 209));
    std::vector<Factor> eight;
    for (int i = 0; i < 8; ++i) eight.push_back(numeric("c" + std::to_string(i), 0, 9));
    const Space grid = make_space(eight, Metric::hybrid);
    const SlabPlan g = plan_slabs(grid, 16, kBudget);  // bench/atlas.py's 10^8 states
    CHECK((g.inner == 2 && g.slab == 1000000 && g.slabs == 100 && g.width == 20971));
    CHECK(plan_slabs(grid, 16, 0).slabs == 1);
    CHECK(plan_slabs(grid, 16, 8).slabs == 1);                                                 // not one cell
    CHECK(plan_slabs(make_space({numeric("a", 0, 99)}, Metric::hybrid), 16, 800).slabs == 1);  // one factor
}
