// Tuned P2M / M2P against the scalar reference on whole fields, for every ISA this machine runs,
// every stencil, D = 1, 2, 3, and lattice / shuffled / clustered / on-face / advected particle sets.
#include "engine/binning.hpp"
#include "kernels/binning_keys.hpp"
#include "kernels/particle_mesh.hpp"
#include "kernels/reference/particle_mesh.hpp"
#include "kernels/stencil_dispatch.hpp"
#include "particle_cases.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

using namespace pmf;
using namespace pmf::kernels;
using test::Layout;

namespace {

template <int D>
Grid<D> test_grid() {
    if constexpr (D == 1) return Grid<1>::make({4500}, {-1}, {2}, {true});
    else if constexpr (D == 2) return Grid<2>::make({41, 38}, {0, -0.5}, {1, 1.5}, {true, false});
    else return Grid<3>::make({19, 12, 34}, {0, 0, 0}, {1, 0.7, 2}, {false, true, true});
}

constexpr int ghosts = 6; // reach(Λ8,4) + 1

/// Max |tuned − reference| over the field after folding the ghosts (what P2M means: on a periodic
/// axis the tuned kernel deposits a lattice particle that crossed the seam into the ghosts next to
/// its neighbours, the reference into the ghosts at the far end), relative to max |reference|.
template <int D>
double p2m_relative_error(std::string_view stencil, const test::ParticleCase<D>& c, int ncomp, Isa isa) {
    MeshField<D> ref(c.grid, ncomp, ghosts), got(c.grid, ncomp, ghosts);
    reference::p2m(stencil, c.p2m_args(ref.view(), ncomp));
    p2m(stencil, c.p2m_args(got.view(), ncomp), isa);
    for (int f = 0; f < ncomp; ++f) {
        sum_ghosts(ref.view(), f, ghost_rules(c.grid));
        sum_ghosts(got.view(), f, ghost_rules(c.grid));
    }
    double err = 0, scale = 0;
    for (int f = 0; f < ncomp; ++f)
        for (std::size_t k = 0; k < ref.storage_size(); ++k) {
            err = std::max(err, double(std::abs(ref.storage(f)[k] - got.storage(f)[k])));
            scale = std::max(scale, double(std::abs(ref.storage(f)[k])));
        }
    return err / scale;
}

template <int D>
double m2p_relative_error(std::string_view stencil, const test::ParticleCase<D>& c, int ncomp, Isa isa) {
    MeshField<D> f(c.grid, ncomp, ghosts);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(-1, 1);
    for (int k = 0; k < ncomp; ++k) {
        for (std::size_t i = 0; i < f.storage_size(); ++i) f.storage(k)[i] = real(U(rng));
        fill_ghosts(f.view(), k, ghost_rules(c.grid)); // M2P reads ghosts filled
    }
    std::vector<std::vector<real>> ref, got;
    reference::m2p(stencil, c.m2p_args(f.view(), ncomp, ref));
    m2p(stencil, c.m2p_args(f.view(), ncomp, got), isa);
    double err = 0, scale = 0;
    for (int k = 0; k < ncomp; ++k)
        for (std::size_t p = 0; p < c.count(); ++p) {
            err = std::max(err, double(std::abs(ref[k][p] - got[k][p])));
            scale = std::max(scale, double(std::abs(ref[k][p])));
        }
    return err / scale;
}

template <int D>
void compare_all() {
    const auto g = test_grid<D>();
    for (Layout layout : {Layout::lattice, Layout::shuffled, Layout::clustered, Layout::faces, Layout::advected}) {
        // three components where the gathers take them in one sweep (lattice: spans ≤ 1; advected:
        // spans to 2, SX = s + 2)
        const int ncomp = layout == Layout::lattice || layout == Layout::advected ? 3 : 1 + int(layout) % 3;
        auto c = test::make_case<D>(layout, g, ncomp, 17 + int(layout));
        // The shuffled set twice: binned by the kernels (kernels::binning_pays holds for it, below)
        // and in its own order.
        for (bool bin : {true, false}) {
            if (!bin && layout != Layout::shuffled) continue;
            c.bin = bin;
            std::array<const real*, D> x;
            for (int d = 0; d < D; ++d) x[d] = c.x[d].data();
            if (layout == Layout::shuffled) { // binned where its stencil and components reach 8 nodes
                EXPECT_TRUE(binning_pays("mp4", ncomp, g, x, c.count()));
                EXPECT_EQ(binning_pays("cic", 1, g, x, c.count()), D == 3);
            }
            if (layout == Layout::lattice || layout == Layout::advected) { // in mesh order: never
                EXPECT_FALSE(binning_pays("lambda64", ncomp, g, x, c.count()));
            }
            for (Isa isa : available_isas())
                for (auto s : stencil_names) {
                    SCOPED_TRACE(std::string(s) + " " + test::to_string(layout) + (bin ? "" : " unbinned") + " " +
                                 std::string(to_string(isa)) + " D=" + std::to_string(D));
                    // 1e-12 relative: the tuned kernels sum the same terms in another order (and with FMA).
                    EXPECT_LE(p2m_relative_error<D>(s, c, ncomp, isa), test::round_off(1e-12));
                    EXPECT_LE(m2p_relative_error<D>(s, c, ncomp, isa), test::round_off(1e-12));
                }
        }
    }
    // The on-face set (particles on nodes, faces and at hi) in random order, without tiles:
    // binned where it has enough particles (1D, 3D here).
    const auto c = test::shuffled_copy(test::make_case<D>(Layout::faces, g, 2, 21), 4);
    std::array<const real*, D> x;
    for (int d = 0; d < D; ++d) x[d] = c.x[d].data();
    EXPECT_EQ(binning_pays("mp4", 2, g, x, c.count()), c.count() >= bin_min_count);
    for (Isa isa : available_isas())
        for (auto s : stencil_names) {
            SCOPED_TRACE(std::string(s) + " faces shuffled " + std::string(to_string(isa)) + " D=" + std::to_string(D));
            EXPECT_LE(p2m_relative_error<D>(s, c, 2, isa), test::round_off(1e-12)); // as above
            EXPECT_LE(m2p_relative_error<D>(s, c, 2, isa), test::round_off(1e-12));
        }
}

} // namespace

TEST(ParticleMesh, TunedMatchesReferenceOnAWalledLattice) {
    // Rows of 65 nodes between walls (no periodic axis): the lattice batches sit at every
    // alignment relative to the 64-byte row boundaries, and reach the wall ghosts.
    const auto g = Grid<2>::make({64, 40}, {-1, 0}, {1, 1}, {false, false});
    const auto c = test::make_case<2>(Layout::lattice, g, 2, 23);
    for (Isa isa : available_isas())
        for (auto s : stencil_names) {
            SCOPED_TRACE(std::string(s) + " " + std::string(to_string(isa)));
            EXPECT_LE(p2m_relative_error<2>(s, c, 2, isa), test::round_off(1e-12)); // as in compare_all
            EXPECT_LE(m2p_relative_error<2>(s, c, 2, isa), test::round_off(1e-12));
        }
}

namespace {

/// 2D lattice tiles go column by column (particle_mesh_impl.hpp deposit_columns), 3D ones batch by
/// batch in mesh order. The displacement of make_case changes sign every few cells, so runs break, restart
/// and have lanes in the neighbouring cell; a few particles moved by two to three cells (in x, and
/// in the slow axis) break them outright.
template <int D>
void compare_columns(const Grid<D>& g) {
    auto c = test::make_case<D>(Layout::lattice, g, 2, 31);
    for (std::size_t p = 97; p < c.count(); p += 613) {
        c.x[0][p] = test::into_domain(g, 0, c.x[0][p] + 2.6 * g.h[0]);
        c.x[D - 1][p + 1] = test::into_domain(g, D - 1, c.x[D - 1][p + 1] - 2.2 * g.h[D - 1]);
    }
    for (Isa isa : available_isas())
        for (auto s : stencil_names) {
            SCOPED_TRACE(std::string(s) + " " + std::string(to_string(isa)) + " D = " + std::to_string(D) +
                         " n_x = " + std::to_string(g.n[0]));
            EXPECT_LE(p2m_relative_error<D>(s, c, 2, isa), test::round_off(1e-12)); // as in compare_all
        }
}

} // namespace

TEST(ParticleMesh, TunedMatchesReferenceOnColumnLattices) {
    // Rows of 64 nodes (periodic, a whole number of batches at every ISA) and of 60 (walls: 59
    // cells, a tail of 4 particles per AVX-512 row).
    compare_columns(Grid<2>::make({64, 48}, {0, 0}, {1, 0.75}, {true, true}));
    compare_columns(Grid<2>::make({59, 40}, {-1, 0}, {1, 1}, {false, false}));
    // 3D: two slabs (32 planes) of rows that cross the periodic seams in y and z; then walls with
    // a row tail, 20 rows per plane and a partial last slab.
    compare_columns(Grid<3>::make({32, 12, 32}, {0, 0, 0}, {1, 0.375, 1}, {true, true, true}));
    compare_columns(Grid<3>::make({27, 20, 21}, {-1, 0, 0}, {1, 1, 1}, {false, false, false}));
}

TEST(ParticleMesh, TunedMatchesReference1D) { compare_all<1>(); }
TEST(ParticleMesh, TunedMatchesReference2D) { compare_all<2>(); }
TEST(ParticleMesh, TunedMatchesReference3D) { compare_all<3>(); }

namespace {

/// Deepest ghost layer (1 = next to the interior) of component 0 that holds a nonzero value.
template <int D>
int deepest_nonzero_layer(MeshField<D>& m) {
    const auto v = m.view();
    int deepest = 0;
    std::array<int, D> extended;
    for (int d = 0; d < D; ++d) extended[d] = v.n[d] + 2 * v.ghost;
    for_each_node<D>(extended, [&](Index<D> i) {
        int depth = 0;
        for (int d = 0; d < D; ++d) {
            i[d] -= v.ghost;
            depth = std::max(depth, i[d] < 0 ? -i[d] : i[d] >= v.n[d] ? i[d] - v.n[d] + 1 : 0);
        }
        if (v.at(0, i) != 0) deepest = std::max(deepest, depth);
    });
    return deepest;
}

/// remesh() folds only mesh_ghost_layers(stencil) ghost layers of its zeroed mesh: P2M must leave
/// the others zero, and the limited fold must then give the full fold's field bit for bit.
template <int D>
void check_reached_layers(const Grid<D>& g, int& tight) {
    for (Layout layout : {Layout::lattice, Layout::faces, Layout::advected}) {
        const auto c = test::make_case<D>(layout, g, 1, 41 + int(layout));
        for (Isa isa : available_isas())
            for (auto s : stencil_names) {
                SCOPED_TRACE(std::string(s) + " " + test::to_string(layout) + " " + std::string(to_string(isa)) +
                             " D=" + std::to_string(D));
                MeshField<D> full(g, 1, ghosts);
                p2m(s, c.p2m_args(full.view(), 1), isa);
                const int layers = mesh_ghost_layers(s);
                const int deepest = deepest_nonzero_layer(full);
                EXPECT_LE(deepest, layers);
                tight += deepest == layers;
                MeshField<D> limited = full;
                sum_ghosts(full.view(), 0, ghost_rules(g));
                sum_ghosts(limited.view(), 0, ghost_rules(g), layers);
                ASSERT_TRUE(test::bitwise_equal(full, limited));
            }
    }
}

} // namespace

TEST(ParticleMesh, FoldOfTheReachedGhostLayersIsTheFullFold) {
    int tight = 0; // cases whose deposit reaches the last layer folded: the bound is not loose
    check_reached_layers(test_grid<2>(), tight);
    check_reached_layers(test_grid<3>(), tight);
    EXPECT_GT(tight, 0);
    // The limit is below the mesh's ghosts for every stencil but Λ8,4, so the test folds fewer.
    EXPECT_LT(mesh_ghost_layers("mp4"), ghosts);
}

TEST(ParticleMesh, UntiledLatticeMatchesTiled) {
    // The same lattice deposited with and without tiles: same field to round-off.
    const auto g = test_grid<2>();
    const auto c = test::make_case<2>(Layout::lattice, g, 1, 3);
    MeshField<2> a(g, 1, ghosts), b(g, 1, ghosts);
    p2m("lambda42", c.p2m_args(a.view(), 1, true));
    p2m("lambda42", c.p2m_args(b.view(), 1, false));
    EXPECT_LE(test::max_abs_diff(a, b), test::round_off(1e-13) * test::max_abs(a));
}

TEST(ParticleMesh, StrayParticlesOfATileAreStillDeposited) {
    // Lattice tiles whose particles moved several cells across slab boundaries (Eulerian CFL 7).
    auto g = Grid<2>::make({64, 64}, {0, 0}, {1, 1}, {true, true});
    auto c = test::make_case<2>(Layout::lattice, g, 1, 9);
    for (auto& y : c.x[1]) y = test::into_domain(g, 1, y + 7.3 * g.h[1]);
    MeshField<2> ref(g, 1, ghosts), got(g, 1, ghosts);
    reference::p2m("mp4", c.p2m_args(ref.view(), 1, false));
    p2m("mp4", c.p2m_args(got.view(), 1, true));
    sum_ghosts(ref.view(), 0, ghost_rules(g));
    sum_ghosts(got.view(), 0, ghost_rules(g));
    EXPECT_LE(test::max_abs_diff(ref, got), test::round_off(1e-12) * test::max_abs(ref));
}

namespace {

/// Particles that the tuned P2M and M2P took one at a time (P2MArgs / M2PArgs::one_by_one).
template <int D>
std::array<std::size_t, 2> one_by_one(std::string_view stencil, const test::ParticleCase<D>& c, Isa isa) {
    MeshField<D> mesh(c.grid, 1, mesh_ghost_layers(stencil));
    std::array<std::size_t, 2> n{~std::size_t(0), ~std::size_t(0)};
    auto pa = c.p2m_args(mesh.view(), 1);
    pa.one_by_one = &n[0];
    kernels::p2m(stencil, pa, isa);
    sum_ghosts(mesh.view(), 0, ghost_rules(c.grid));
    fill_ghosts(mesh.view(), 0, ghost_rules(c.grid));
    std::vector<std::vector<real>> out;
    auto ma = c.m2p_args(mesh.view(), 1, out);
    ma.one_by_one = &n[1];
    kernels::m2p(stencil, ma, isa);
    return n;
}

/// Lanes of a batch of reals on `isa` (16, 32, 64-byte registers).
std::size_t lanes(Isa isa) {
    return (isa == Isa::sse2 ? 16 : isa == Isa::avx2 ? 32 : 64) / sizeof(real);
}

/// Lattice and advected sets on a grid, against how many particles may go one at a time.
template <int D>
void check_paths(const Grid<D>& g) {
    std::size_t rows = 1;
    for (int d = 1; d < D; ++d) rows *= std::size_t(g.n[d]);
    const std::size_t row = std::size_t(g.n[0]);
    for (Layout layout : {Layout::lattice, Layout::advected, Layout::shuffled}) {
        auto c = test::make_case<D>(layout, g, 1, 5);
        c.bin = false; // the shuffled set in its own order (the binned one: PermutedLatticeIsBinned…)
        for (Isa isa : available_isas())
            for (auto s : stencil_names) {
                const std::size_t W = lanes(isa);
                const auto n = one_by_one<D>(s, c, isa);
                SCOPED_TRACE(std::string(s) + " " + test::to_string(layout) + " " + std::string(to_string(isa)) +
                             " D=" + std::to_string(D) + " row of " + std::to_string(row) + ": p2m " +
                             std::to_string(n[0]) + ", m2p " + std::to_string(n[1]) + " of " +
                             std::to_string(c.count()));
                if (std::getenv("PMF_PATHS")) // the figures quoted below
                    std::printf("D=%d row %zu %-8s %-6s %-8s p2m %zu m2p %zu of %zu\n", D, row,
                                test::to_string(layout), std::string(to_string(isa)).c_str(),
                                std::string(s).c_str(), n[0], n[1], c.count());
                // Written, and at most every particle (n starts at ~0).
                EXPECT_LE(n[0], c.count());
                EXPECT_LE(n[1], c.count());
                if (layout == Layout::shuffled) {
                    // The counter counts: a shuffled set is nearly all scalar (measured: ≥ 99.2 %
                    // on every ISA and stencil; PMF_PATHS=1 prints the counts), but where the
                    // kernels gather (M2P) or scatter (P2M) its batches node by node: then only
                    // the set's tail and the rare batch with a lane past a wall go one by one, and
                    // in P2M the batches where two lanes share a first node (measured: 16 to 80 of
                    // 5120 in 2D, 48 of 24576 in 3D).
                    if (kernels::p2m_scatters_scattered<D>(s, 1, isa)) EXPECT_LE(n[0], W + c.count() / 20);
                    else EXPECT_GE(n[0], c.count() * 9 / 10);
                    if (kernels::m2p_gathers_scattered<D>(s, 1, isa)) EXPECT_LE(n[1], W + c.count() / 100);
                    else EXPECT_GE(n[1], c.count() * 9 / 10);
                    continue;
                }
                const bool bench_stencil = s == "cic" || s == "mp4" || s == "lambda42";
                // Rows that are no multiple of W: cut by rows (kernels::lattice_row_length), each
                // row's last row mod W particles go one at a time; otherwise a batch across a row's
                // end has its lanes in two rows and goes to the scalar path, so such a row costs W
                // (before the cut by rows, the 3D walled lattice sent 2969 of 14025 particles to
                // the scalar path on AVX-512, now 425; with the cut undone this test fails 64 times).
                // Plus, per tile (P2M), a tail of < W after the last whole batch, and the particles
                // that a periodic slow axis carries across its seam, out of their slab's band
                // (deferred: up to one plane's worth per seam); plus the set's tail.
                const std::size_t slab_seam = g.periodic[D - 1] ? rows / std::size_t(g.n[D - 1]) * row : 0;
                const bool by_rows = kernels::lattice_row_length(g, c.count(), int(W)) != 0;
                const std::size_t bound_m2p = rows * (by_rows ? row % W : row % W ? W : 0) + W;
                const std::size_t bound_p2m = bound_m2p + c.tiles.size() * W + slab_seam;
                if (layout == Layout::lattice) {
                    // Every stencil. The odd supports (M3, Λ2), whose cell is the nearest node, put
                    // a particle that crossed a periodic seam from node 0 in cell n: before
                    // BatchLocation::unwrap took it back from there too, 14 % of this 3D set and
                    // 5.6 % of the 2D one went to their scalar path.
                    EXPECT_LE(n[0], bound_p2m);
                    EXPECT_LE(n[1], bound_m2p);
                } else if (layout == Layout::advected && bench_stencil) {
                    // Spreads of up to 2–3 cells: batches beyond the spreads shape() takes go one at
                    // a time (measured on the periodic grids: ≤ 2.5 %; 5 % allowed on top of the
                    // row ends).
                    EXPECT_LE(n[0], bound_p2m + c.count() / 20);
                    EXPECT_LE(n[1], bound_m2p + c.count() / 20);
                }
                // Not asserted for the other stencils' advected sets, whose spreads may not fit the
                // registers: Λ6,4 sends 45 % of the 2D set to the scalar path on AVX-512, M3 and Λ2
                // up to 25 % on SSE2 (no spread along x fits its 2 lanes).
            }
    }
}

} // namespace

TEST(ParticleMesh, LatticeBatchesStayOnTheVectorPaths) {
    // P2MArgs / M2PArgs::one_by_one: a change that sent lattice, seam or spread batches, or the
    // batches after a row's end, to the scalar path would still give the right fields (the other
    // tests) but would show here. Rows of 64 and 32 nodes (periodic: whole batches), and of 65
    // and 33 (walls: a batch per row across its end).
    check_paths(Grid<2>::make({64, 40}, {0, 0}, {1, 0.625}, {true, true}));
    check_paths(Grid<3>::make({32, 16, 24}, {0, 0, 0}, {1, 0.5, 0.75}, {true, true, true}));
    check_paths(Grid<2>::make({64, 40}, {0, 0}, {1, 0.625}, {false, false}));
    check_paths(Grid<3>::make({32, 16, 24}, {0, 0, 0}, {1, 0.5, 0.75}, {false, false, false}));
}

namespace {

/// A lattice in random order, without tiles: the tuned kernels bin it back (binning_pays) and
/// then take nearly all of it on their vector paths, as the lattice in mesh order.
template <int D>
void check_permuted_lattice(const Grid<D>& g) {
    const auto in_order = test::make_case<D>(Layout::lattice, g, 1, 5);
    std::vector<std::size_t> order;
    const auto c = test::shuffled_copy(in_order, 3, &order);
    std::array<const real*, D> x;
    for (int d = 0; d < D; ++d) x[d] = c.x[d].data();
    for (Isa isa : available_isas())
        for (auto s : {"cic", "mp4", "lambda42"}) {
            const bool pays = binning_pays(s, 1, g, x, c.count());
            EXPECT_EQ(pays, !(D == 2 && std::string_view(s) == "cic")) << s; // 2D CIC: 4 nodes a particle
            if (!pays) continue;
            const auto binned = one_by_one<D>(s, c, isa);
            const auto lattice = one_by_one<D>(s, in_order, isa);
            if (std::getenv("PMF_PATHS"))
                std::printf("D=%d permuted %-6s %-8s p2m %zu m2p %zu (in order %zu %zu) of %zu\n", D,
                            std::string(to_string(isa)).c_str(), s, binned[0], binned[1], lattice[0], lattice[1],
                            c.count());
            SCOPED_TRACE(std::string(s) + " " + std::string(to_string(isa)) + " D=" + std::to_string(D));
            // Sorted by nearest node, the lattice (moved < ½ cell) is in mesh order again, in the
            // same tiles: the same batches go one at a time (by cell, 25 % of the 2D set did on
            // AVX-512 with M'4, where the lattice in order sends 15 of 2560).
            EXPECT_EQ(binned[0], lattice[0]);
            EXPECT_EQ(binned[1], lattice[1]);
            // And the same sums in the same order: the fields and values are bitwise those of
            // the lattice in mesh order with its tiles.
            MeshField<D> got(g, 1, ghosts), want(g, 1, ghosts);
            p2m(s, c.p2m_args(got.view(), 1), isa);
            p2m(s, in_order.p2m_args(want.view(), 1), isa);
            EXPECT_EQ(test::max_abs_diff(got, want), 0.0);
            std::vector<std::vector<real>> v, w;
            release_binning_scratch(); // the next binned call allocates it again
            m2p(s, c.m2p_args(got.view(), 1, v), isa);
            m2p(s, in_order.m2p_args(got.view(), 1, w), isa);
            std::size_t same = 0;
            for (std::size_t p = 0; p < c.count(); ++p) same += v[0][p] == w[0][order[p]];
            EXPECT_EQ(same, c.count());
        }
}

} // namespace

TEST(ParticleMesh, BinningSamplesOneBatchIn64AndStillDecides) {
    // kernels::bin_sample_count: one in 64 of the set's batches of 8, from 16 to bin_samples. A
    // fixed 256 made the sample cost more than a 4096-particle M2P.
    EXPECT_EQ(bin_sample_count(bin_min_count), 16u);
    EXPECT_EQ(bin_sample_count(4096), 16u);
    EXPECT_EQ(bin_sample_count(32768), 64u);
    EXPECT_EQ(bin_sample_count(131072), bin_samples);
    EXPECT_EQ(bin_sample_count(std::size_t(1) << 32), bin_samples);
    // At the fewest samples (16, a 64² set of 4096) the rule still tells the sets apart: the
    // advected lattice in mesh order is left as it is, the same particles shuffled are binned.
    const auto g = Grid<2>::make({64, 64}, {0, 0}, {1, 1}, {true, true});
    const auto lattice = test::make_case<2>(Layout::advected, g, 1, 3);
    const auto shuffled = test::make_case<2>(Layout::shuffled, g, 1, 3);
    ASSERT_EQ(bin_sample_count(lattice.count()), 16u);
    ASSERT_EQ(bin_sample_count(shuffled.count()), 16u);
    EXPECT_FALSE(binning_pays("mp4", 1, g, {lattice.x[0].data(), lattice.x[1].data()}, lattice.count()));
    EXPECT_TRUE(binning_pays("mp4", 1, g, {shuffled.x[0].data(), shuffled.x[1].data()}, shuffled.count()));
}

TEST(ParticleMesh, LatticeInMeshOrderIsNotBinned) {
    // Rows whose length divides the count: samples at j·(count − 1)/256 were all a row's last
    // particle (the M2P benchmarks' 128³ lattice was binned, m2p3/3d/mp4 9.5 → 24 ns); 64³ cells.
    const auto xs = [](const test::ParticleCase<3>& c) {
        return std::array<const real*, 3>{c.x[0].data(), c.x[1].data(), c.x[2].data()};
    };
    for (bool periodic : {true, false}) {
        const auto g = Grid<3>::make({64, 64, 64}, {0, 0, 0}, {1, 1, 1}, {periodic, periodic, periodic});
        const int nx = g.n[0], ny = g.n[1], nz = g.n[2]; // nodes: 64, or 65 between walls
        const auto c = test::make_case<3>(Layout::lattice, g, 1, 5);
        ASSERT_EQ(c.count(), g.nodes());
        EXPECT_FALSE(binning_pays("lambda64", 1, g, xs(c), c.count())) << periodic;
        // The same lattice with y fastest: every step a row, all batches scalar.
        auto t = c;
        std::size_t p = 0;
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i < nx; ++i)
                for (int j = 0; j < ny; ++j, ++p)
                    for (int d = 0; d < 3; ++d) t.x[d][p] = c.x[d][std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k)];
        EXPECT_TRUE(binning_pays("mp4", 1, g, xs(t), t.count())) << periodic;
        // Every batch spread by a cell along y (z): lanes 2, 3, 6 and 7 of each 8 half a cell back,
        // in the cell before, so that half the consecutive pairs step a row (a plane) back or
        // ahead. The kernels take these batches as spreads, and the nearest nodes are in mesh
        // order. Counting far pairs alone (git c664b4b) binned it; with lanes 4–7 back (a quarter
        // of the pairs far, floor/3d/mp4/engine_m2p3_spread_{y,z}) it cost those benchmarks
        // 11 → 25 ns.
        for (int axis : {1, 2}) {
            auto u = c;
            p = 0;
            for (int k = 0; k < nz; ++k)
                for (int j = 0; j < ny; ++j)
                    for (int i = 0; i < nx; ++i, ++p) {
                        const int at[3] = {i, j, k};
                        for (int d = 0; d < 3; ++d) {
                            const double back = d == axis && i % 4 >= 2 ? 0.5 : 0.0;
                            const double cells = at[d] + 0.2 + 0.15 * std::sin(0.1 * (i + 2 * j + 3 * k) + d) - back;
                            u.x[d][p] = test::into_domain(g, d, g.lo[d] + cells * g.h[d]);
                        }
                    }
            EXPECT_FALSE(binning_pays("mp4", 3, g, xs(u), u.count())) << periodic << " axis " << axis;
        }
        // A strip of the lattice 12 nodes wide in x, in mesh order: one batch in three holds a
        // row's end, a step ahead by 52 cells or more, and is no vector batch; sorted, it stays
        // (a first form of the batch rule, a far step by both keys anywhere in the batch, binned it).
        test::ParticleCase<3> strip;
        for (std::size_t q = 0; q < c.count(); ++q)
            if (int(q % std::size_t(nx)) < 12)
                for (int d = 0; d < 3; ++d) strip.x[d].push_back(c.x[d][q]);
        ASSERT_LE(g.nodes(), 8 * strip.count()); // dense enough to be considered at all
        EXPECT_FALSE(binning_pays("mp4", 1, g, xs(strip), strip.count())) << periodic;
    }
    // Sorted by cell (make_case bins it), clustered or not, and a uniform set sorted by cell at 8
    // cells a particle, whose gaps ahead often exceed 4 + 2 · 8 cells: the binning would leave
    // them as they are.
    const auto g = test_grid<3>();
    for (Layout layout : {Layout::clustered, Layout::faces}) {
        const auto c = test::make_case<3>(layout, g, 1, 9);
        ASSERT_GE(c.count(), bin_min_count);
        EXPECT_FALSE(binning_pays("mp4", 1, g, xs(c), c.count())) << test::to_string(layout);
    }
    // (A first form of the batch rule, a far step by both keys anywhere in the batch, binned the
    // sorted one.)
    const auto big = Grid<3>::make({40, 40, 40}, {0, 0, 0}, {1, 1, 1}, {true, true, true});
    auto sparse = test::make_case<3>(Layout::shuffled, big, 1, 10); // 2 particles a node, shuffled
    const std::size_t m = big.nodes() / 8;
    for (auto& x : sparse.x) x.resize(m);
    Binning<3> b;
    b.compute(big, xs(sparse), m);
    auto sorted = sparse;
    for (std::size_t q = 0; q < m; ++q)
        for (int d = 0; d < 3; ++d) sorted.x[d][q] = sparse.x[d][b.permutation()[q]];
    EXPECT_TRUE(binning_pays("mp4", 1, big, xs(sparse), m));
    EXPECT_FALSE(binning_pays("mp4", 1, big, xs(sorted), m));
}

TEST(ParticleMesh, BinnedCallInsideAParallelRegion) {
    // Each thread of an enclosing team makes its own binned call (its own scratch; the kernels'
    // regions then run on one thread): the fields are bitwise those of the call made outside.
    const auto g = Grid<3>::make({24, 20, 34}, {0, 0, 0}, {1, 1, 2}, {true, true, false});
    const auto c = test::make_case<3>(Layout::shuffled, g, 2, 8);
    MeshField<3> want(g, 2, ghosts);
    test::with_threads(2, [&] { p2m("mp4", c.p2m_args(want.view(), 2)); });
    std::vector<MeshField<3>> got(2, MeshField<3>(g, 2, ghosts));
    std::vector<std::vector<std::vector<real>>> v(2);
    test::with_threads(2, [&] {
#pragma omp parallel num_threads(2)
        {
            const int t = omp_get_thread_num();
            p2m("mp4", c.p2m_args(got[t].view(), 2));
            m2p("mp4", c.m2p_args(want.view(), 2, v[t]));
        }
    });
    std::vector<std::vector<real>> w;
    m2p("mp4", c.m2p_args(want.view(), 2, w));
    for (int t = 0; t < 2; ++t) {
        EXPECT_TRUE(test::bitwise_equal(got[t], want)) << t;
        for (int k = 0; k < 2; ++k) EXPECT_EQ(0, std::memcmp(v[t][k].data(), w[k].data(), w[k].size() * sizeof(real))) << t;
    }
}

TEST(ParticleMesh, PermutedLatticeIsBinnedBackOntoTheVectorPaths) {
    check_permuted_lattice(Grid<2>::make({64, 40}, {0, 0}, {1, 0.625}, {true, true}));
    check_permuted_lattice(Grid<3>::make({32, 16, 24}, {0, 0, 0}, {1, 0.5, 0.75}, {true, true, true}));
    check_permuted_lattice(Grid<3>::make({32, 16, 24}, {0, 0, 0}, {1, 0.5, 0.75}, {false, false, false}));
}

TEST(ParticleMesh, LatticeRowsAreCutWhereShort) {
    // Pins kernels::lattice_row_length itself, which the paths test above also uses for its bound:
    // rows that are no multiple of W are cut where they hold at most 32 batches (129 nodes
    // between walls: at W = 8, not at W = 2 or 4, where they are 64 and 32.25 batches); whole
    // multiples of W, long rows and sets that are no lattice are not.
    const auto walls3 = Grid<3>::make({128, 16, 8}, {0, 0, 0}, {1, 0.125, 0.0625}, {false, false, false});
    const auto periodic3 = Grid<3>::make({128, 16, 8}, {0, 0, 0}, {1, 0.125, 0.0625}, {true, true, true});
    const auto walls2 = Grid<2>::make({1024, 8}, {0, 0}, {1, 1.0 / 128}, {false, false});
    for (int W : {2, 4, 8}) {
        EXPECT_EQ(kernels::lattice_row_length(walls3, walls3.nodes(), W), W == 8 ? 129u : 0u) << W;
        EXPECT_EQ(kernels::lattice_row_length(walls3, walls3.nodes() - 1, W), 0u) << W;
        EXPECT_EQ(kernels::lattice_row_length(periodic3, periodic3.nodes(), W), 0u) << W;
        EXPECT_EQ(kernels::lattice_row_length(walls2, walls2.nodes(), W), 0u) << W; // 1025 > 32 W
    }
    EXPECT_EQ(kernels::lattice_row_length(Grid<1>::make({64}, {0}, {1}, {false}), 65, 8), 0u);
}

TEST(Isa, ForcedFromTheEnvironment) {
    // Run by the ctests isa_forced_sse2 and isa_forced_unknown (tests/CMakeLists.txt) with
    // PMF_FORCE_ISA set and PMF_EXPECT_ISA saying what it must give; skipped without them.
    const char* want = std::getenv("PMF_EXPECT_ISA");
    if (!want) GTEST_SKIP() << "PMF_EXPECT_ISA not set";
    if (std::string_view(want) == "error") {
        test::expect_error([] { (void)active_isa(); },
                           "active_isa (PMF_FORCE_ISA): unknown ISA 'avx1024'; allowed: sse2, avx2, avx512");
        return;
    }
    ASSERT_EQ(active_isa(), parse_isa(want));
    // The kernels called without an ISA run the forced one: bitwise the fields of that ISA named.
    const auto g = test_grid<3>();
    const auto c = test::make_case<3>(Layout::lattice, g, 1, 3);
    MeshField<3> by_default(g, 1, 3), named(g, 1, 3);
    p2m("mp4", c.p2m_args(by_default.view(), 1));
    p2m("mp4", c.p2m_args(named.view(), 1), parse_isa(want));
    EXPECT_TRUE(test::bitwise_equal(by_default, named));
}

TEST(ParticleMesh, BadInputIsNamed) {
    auto g = Grid<2>::make({16, 16}, {0, 0}, {1, 1}, {true, false});
    // Two value components so that the "2 requested" check below reads valid arrays.
    auto c = test::make_case<2>(Layout::shuffled, g, 2, 1);
    MeshField<2> f(g, 1, 3);
    using test::expect_error;
    // Outside the non-periodic axis.
    auto bad = c;
    bad.x[1][42] = real(1.5);
    expect_error([&] { p2m("mp4", bad.p2m_args(f.view(), 1)); },
                 "pmf::p2m: particle 42 has x[1] = 1.5 outside the non-periodic domain [0, 1]");
    std::vector<std::vector<real>> out;
    expect_error([&] { m2p("mp4", bad.m2p_args(f.view(), 1, out)); }, "pmf::m2p: particle 42 has x[1] = 1.5");
    // The reference kernels check each particle before its deposit, as the tuned ones do.
    expect_error([&] { reference::p2m("mp4", bad.p2m_args(f.view(), 1)); },
                 "reference::p2m: particle 42 has x[1] = 1.5 outside the non-periodic domain [0, 1]");
    expect_error([&] { reference::m2p("mp4", bad.m2p_args(f.view(), 1, out)); },
                 "reference::m2p: particle 42 has x[1] = 1.5");
    bad.x[1][42] = std::nan("");
    expect_error([&] { p2m("cic", bad.p2m_args(f.view(), 1)); }, "particle 42 has x[1] = nan");
    expect_error([&] { reference::p2m("cic", bad.p2m_args(f.view(), 1)); }, "particle 42 has x[1] = nan");
    // Mismatched shapes, too few ghosts, unknown stencil and ISA names.
    MeshField<2> other(Grid<2>::make({16, 12}, {0, 0}, {1, 1}, {true, false}), 1, 3);
    expect_error([&] { p2m("mp4", c.p2m_args(other.view(), 1)); }, "mesh axis 1 has 13 nodes but the grid has 17");
    expect_error([&] { p2m("lambda64", c.p2m_args(f.view(), 1)); }, "stencil 'lambda64' needs 5 ghost layers, the mesh has 3");
    expect_error([&] { m2p("mp4", c.m2p_args(other.view(), 1, out)); }, "mesh axis 1 has 13 nodes but the grid has 17");
    expect_error([&] { p2m("mp5", c.p2m_args(f.view(), 1)); }, "unknown stencil 'mp5'; allowed:");
    expect_error([&] { m2p("mp5", c.m2p_args(f.view(), 1, out)); }, "unknown stencil 'mp5'; allowed:");
    expect_error([&] { reference::m2p("mp5", c.m2p_args(f.view(), 1, out)); }, "unknown stencil 'mp5'; allowed:");
    expect_error([&] { (void)parse_isa("avx1024"); }, "unknown ISA 'avx1024'; allowed: sse2, avx2, avx512");
    expect_error([&] { p2m("mp4", c.p2m_args(f.view(), 2)); }, "mesh has 1 components, 2 requested");

    // The same messages where the kernels bin the set first (2048 shuffled particles): the
    // binning names the particle by its index in the caller's order.
    const auto g2 = Grid<2>::make({32, 32}, {0, 0}, {1, 1}, {true, false});
    auto big = test::make_case<2>(Layout::shuffled, g2, 1, 2);
    MeshField<2> f2(g2, 1, 3);
    ASSERT_TRUE(binning_pays("mp4", 1, g2, {big.x[0].data(), big.x[1].data()}, big.count()));
    big.x[1][1042] = real(1.5);
    expect_error([&] { p2m("mp4", big.p2m_args(f2.view(), 1)); },
                 "pmf::p2m: particle 1042 has x[1] = 1.5 outside the non-periodic domain [0, 1]");
    expect_error([&] { m2p("mp4", big.m2p_args(f2.view(), 1, out)); }, "pmf::m2p: particle 1042 has x[1] = 1.5");
    big.x[0][7] = std::nan("");
    expect_error([&] { m2p("mp4", big.m2p_args(f2.view(), 1, out)); }, "pmf::m2p: particle 7 has x[0] = nan");
}

namespace {
/// Positions on `g` that a key pass can get wrong: random ones, every cell face and every midpoint
/// between nodes (where the nearest node changes), the domain's ends, just past them, and NaN
/// (outside: key 0 and reported); 2003 of them, no multiple of any vector width.
template <int D>
std::array<std::vector<real>, D> key_cases(const Grid<D>& g, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    const std::size_t n = 2003;
    std::array<std::vector<real>, D> x;
    for (int d = 0; d < D; ++d) {
        std::uniform_real_distribution<double> U(g.lo[d], g.hi(d));
        std::uniform_int_distribution<int> cell(0, g.n[d]);
        x[d].resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            switch (i % 5) {
            case 0: x[d][i] = real(U(rng)); break;
            case 1: x[d][i] = real(g.lo[d] + cell(rng) * g.h[d]); break;         // a cell face
            case 2: x[d][i] = real(g.lo[d] + (cell(rng) + 0.5) * g.h[d]); break; // between two nodes
            case 3: x[d][i] = real(i % 2 ? g.lo[d] : g.hi(d)); break;
            default: x[d][i] = real(U(rng));
            }
        }
    }
    x[D - 1][1001] = real(g.hi(D - 1) + 1e-9);         // just past the upper end
    x[0][1500] = real(g.lo[0] - 1e-12);               // just below the lower end
    x[0][1700] = std::numeric_limits<real>::quiet_NaN(); // not a number
    return x;
}
} // namespace

/// The SIMD key pass of every ISA gives the keys of the plain pass (pmf::bin_keys) particle by
/// particle and reports the same first particle outside, by cell and by nearest node, periodic and
/// not, over ranges that start and end off the vector width; and Binning::compute with it gives the
/// plain pass's permutation at 1 and 2 threads.
TEST(Binning, TunedKeyPassGivesThePlainKeys) {
    const auto check = [&]<int D>(const Grid<D>& g) {
        const auto x = key_cases<D>(g, 5 + D);
        std::array<const real*, D> p;
        for (int d = 0; d < D; ++d) p[d] = x[d].data();
        const std::size_t n = x[0].size();
        for (auto by : {Binning<D>::Key::cell, Binning<D>::Key::nearest_node}) {
            const auto kp = Binning<D>::key_params(g, by);
            std::vector<std::uint32_t> plain(n), tuned(n);
            for (std::size_t b : {std::size_t(0), std::size_t(3), std::size_t(1002)}) {
                const std::size_t e = n - b / 3;
                const std::size_t bad_plain = bin_keys<D>(kp, p, b, e, plain.data());
                for (Isa isa : available_isas()) {
                    std::fill(tuned.begin(), tuned.end(), 7u);
                    const std::size_t bad_tuned = tuned_bin_keys<D>(isa)(kp, p, b, e, tuned.data());
                    EXPECT_EQ(bad_tuned, bad_plain) << to_string(isa) << " D=" << D << " b=" << b;
                    std::size_t differ = 0;
                    for (std::size_t i = b; i < e; ++i) differ += tuned[i] != plain[i];
                    EXPECT_EQ(differ, 0u) << to_string(isa) << " D=" << D << " b=" << b;
                    if (b > 0) {
                        EXPECT_EQ(tuned[b - 1], 7u) << "wrote before b";
                    }
                    if (e < n) {
                        EXPECT_EQ(tuned[e], 7u) << "wrote past e";
                    }
                }
            }
        }
        // Through Binning::compute (inside the domain only: an outside particle is an error).
        auto y = x;
        for (int d = 0; d < D; ++d)
            for (auto& v : y[d])
                if (!(v >= g.lo[d] && v <= g.hi(d))) v = real(g.lo[d]);
        for (int d = 0; d < D; ++d) p[d] = y[d].data();
        Binning<D> ref, fast;
        ref.compute(g, p, n, "test", Binning<D>::Key::nearest_node);
        for (int threads : {1, 2})
            for (Isa isa : available_isas()) {
                test::with_threads(threads, [&] {
                    fast.compute(g, p, n, "test", Binning<D>::Key::nearest_node, tuned_bin_keys<D>(isa));
                });
                EXPECT_TRUE(std::ranges::equal(ref.permutation(), fast.permutation())) << to_string(isa) << threads;
            }
    };
    check(Grid<1>::make({37}, {-1}, {2}, {true}));
    check(Grid<2>::make({40, 37}, {-1, 0}, {1, 2}, {true, false}));
    check(Grid<3>::make({12, 10, 9}, {0, 0, 0.5}, {1, 1.5, 3}, {false, true, true}));
}
