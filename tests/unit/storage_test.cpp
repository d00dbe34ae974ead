// ParticleSet storage, mesh fields with ghosts, and binning.
#include "engine/binning.hpp"
#include "engine/particles.hpp"
#include "support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <utility>

using namespace pmf;

namespace {
struct Charge : field::Scalar {
    static constexpr std::string_view label = "charge";
};
struct Velocity : field::Transient<2> {
    static constexpr std::string_view label = "velocity";
};
using Set2 = ParticleSet<2, Charge, Velocity>;
} // namespace

TEST(ParticleSet, LayoutIsBlockedAlignedAndPadded) {
    Set2 s(100);
    EXPECT_EQ(Set2::ncomp, 5);
    EXPECT_EQ(s.capacity() % block_size, 0u);
    for (int c = 0; c < Set2::ncomp; ++c) EXPECT_EQ(reinterpret_cast<std::uintptr_t>(s.column(c)) % alignment, 0u);
    for (std::size_t i = 100; i < s.capacity(); ++i) EXPECT_EQ(s.get<Charge>()[i], 0.0); // zero tail
    static_assert(std::is_trivially_copyable_v<Set2::View>);
    auto v = s.view();
    EXPECT_EQ(v.get<Velocity>(1), s.get<Velocity>(1));
    EXPECT_EQ(v.pos(1), s.pos(1));
    static_assert(Set2::carries<Charge> && !Set2::carries<field::Scalar>);
}

TEST(AlignedBuffer, ZeroedAlignedAndLargeOnesOnHugePageBoundaries) {
    // 64-byte alignment always; from 4 MiB on, 2 MiB (the huge-page advice needs whole pages).
    for (std::size_t n : {std::size_t(3), std::size_t(1000), (std::size_t(4) << 20) / sizeof(double) + 5}) {
        AlignedBuffer<double> b(n);
        const auto at = reinterpret_cast<std::uintptr_t>(b.data());
        EXPECT_EQ(at % alignment, 0u) << n;
        if (n * sizeof(double) >= (std::size_t(4) << 20)) {
            EXPECT_EQ(at % (std::size_t(2) << 20), 0u) << n;
        }
        EXPECT_TRUE(std::all_of(b.data(), b.data() + n, [](double x) { return x == 0.0; })) << n;
        b[n - 1] = 7;
        AlignedBuffer<double> c = b; // copies keep the contents
        EXPECT_EQ(c.size(), n);
        EXPECT_EQ(c[n - 1], 7.0);
    }
}

TEST(ParticleSet, ResizeAppendRemovePermute) {
    Set2 s(10);
    for (int i = 0; i < 10; ++i) {
        s.pos(0)[i] = i;
        s.get<Charge>()[i] = 10 * i;
    }
    s.resize(300); // grows: old values kept, new ones zero
    EXPECT_EQ(s.pos(0)[9], 9.0);
    EXPECT_EQ(s.pos(0)[299], 0.0);
    s.resize(10);
    Set2 t(3);
    t.get<Charge>()[2] = 7;
    s.append(t);
    ASSERT_EQ(s.size(), 13u);
    EXPECT_EQ(s.get<Charge>()[12], 7.0);

    std::vector<std::uint8_t> mask(13, 0);
    mask[0] = mask[5] = mask[12] = 1;
    EXPECT_EQ(s.remove_if(mask), 3u);
    ASSERT_EQ(s.size(), 10u);
    EXPECT_EQ(s.pos(0)[0], 1.0); // order of the others kept
    EXPECT_EQ(s.pos(0)[4], 6.0);
    EXPECT_EQ(s.get<Charge>()[s.capacity() - 1], 0.0);

    // permute: every component of every particle follows the permutation (a shuffle: no fixed
    // structure such as a reversal that a wrong index could still satisfy), the padded tail stays zero.
    for (int c = 0; c < Set2::ncomp; ++c)
        for (std::size_t i = 0; i < s.size(); ++i) s.column(c)[i] = real(100 * c) + real(i) + real(0.5);
    std::vector<std::vector<real>> before(Set2::ncomp);
    for (int c = 0; c < Set2::ncomp; ++c) before[c].assign(s.column(c), s.column(c) + s.size());
    std::vector<std::uint32_t> perm(10);
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), std::mt19937(5));
    ASSERT_FALSE(std::is_sorted(perm.begin(), perm.end()));
    s.permute(perm);
    ASSERT_EQ(s.size(), 10u);
    for (int c = 0; c < Set2::ncomp; ++c) {
        for (std::size_t i = 0; i < s.size(); ++i)
            EXPECT_EQ(s.column(c)[i], before[c][perm[i]]) << "component " << c << ", particle " << i;
        for (std::size_t i = s.size(); i < s.capacity(); ++i) EXPECT_EQ(s.column(c)[i], 0.0) << c << ", " << i;
    }
    EXPECT_THROW(s.permute(std::vector<std::uint32_t>(3)), Error);
    EXPECT_THROW(s.remove_if(std::vector<std::uint8_t>(4)), Error);
}

TEST(ParticleSet, PermuteRejectsAnOutOfRangeEntryBeforeMovingAnything) {
    Set2 s(6);
    for (int c = 0; c < Set2::ncomp; ++c)
        for (std::size_t i = 0; i < 6; ++i) s.column(c)[i] = real(10 * c) + real(i);
    const std::vector<std::vector<std::uint32_t>> bad = {{5, 4, 3, 6, 1, 0}, {0xffffffffu, 1, 2, 3, 4, 5}};
    const char* const expect[] = {"pmf::ParticleSet::permute: entry 3 is 6, out of range for 6 particles",
                                  "pmf::ParticleSet::permute: entry 0 is 4294967295, out of range for 6 particles"};
    for (std::size_t t = 0; t < bad.size(); ++t) {
        try {
            s.permute(bad[t]);
            ADD_FAILURE() << "no error for case " << t;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(expect[t]), std::string::npos) << e.what();
        }
        for (int c = 0; c < Set2::ncomp; ++c)
            for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(s.column(c)[i], real(10 * c) + real(i)) << c << ", " << i;
    }
}

TEST(MeshField, RowsAndPlanesAreAnOddNumberOfLinesApart) {
    // engine/mesh.hpp: power-of-two strides put a column of nodes in a few cache sets.
    constexpr std::ptrdiff_t a = std::ptrdiff_t(alignment / sizeof(real));
    for (int ghost : {0, 3, 6}) {
        MeshField<3> f(Grid<3>::periodic_box(128, 0.0, 1.0), 1, ghost);
        const auto v = f.view();
        EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data) % alignment, 0u); // node 0 of every row stays aligned
        for (int d = 1; d < 3; ++d) {
            EXPECT_EQ(v.stride[d] % a, 0) << "axis " << d << ", ghost " << ghost;
            EXPECT_EQ(v.stride[d] / a % 2, 1) << "axis " << d << ", ghost " << ghost;
        }
        EXPECT_GE(v.stride[1], 128 + 2 * ghost);
        EXPECT_GE(v.stride[2], v.stride[1] * (128 + 2 * ghost));
    }
}

TEST(MeshField, GhostFillPeriodicEvenOdd) {
    auto g = Grid<2>::make({8, 6}, {0, 0}, {1, 1}, {true, false}); // 8 x 7 nodes
    MeshField<2> f(g, 1, 2);
    auto v = f.view();
    for_each_node<2>(v.n, [&](const Index<2>& i) { v.at(0, i) = 1 + i[0] + 100 * i[1]; });
    GhostRules<2> r{{{Ghost::periodic, Ghost::periodic}, {Ghost::even, Ghost::odd}}};
    fill_ghosts(v, 0, r);
    EXPECT_EQ(v.at(0, {-1, 3}), v.at(0, {7, 3}));
    EXPECT_EQ(v.at(0, {8, 3}), v.at(0, {0, 3}));
    EXPECT_EQ(v.at(0, {9, 3}), v.at(0, {1, 3}));
    EXPECT_EQ(v.at(0, {2, -2}), v.at(0, {2, 2}));   // even about node 0
    EXPECT_EQ(v.at(0, {2, 8}), -v.at(0, {2, 4}));   // odd about node 6
    EXPECT_EQ(v.at(0, {-1, -1}), v.at(0, {7, 1}));  // corner: both rules
    EXPECT_EQ(v.at(0, {9, 7}), -v.at(0, {1, 5}));
}

TEST(MeshField, GhostSumFoldsImagesAndIsTheAdjointOfFill) {
    // <fill(u), w>_extended = <u, sum(w)>_interior for every u, w: sum_ghosts is the transpose of
    // fill_ghosts, which is what makes P2M followed by sum_ghosts the exact adjoint of M2P.
    auto g = Grid<2>::make({6, 5}, {0, 0}, {1, 1}, {true, false});
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-1, 1);
    for (Ghost wall : {Ghost::even, Ghost::odd}) {
        GhostRules<2> r{{{Ghost::periodic, Ghost::periodic}, {wall, Ghost::even}}};
        MeshField<2> u(g, 1, 2), w(g, 1, 2);
        auto uv = u.view(), wv = w.view();
        for_each_node<2>(uv.n, [&](const Index<2>& i) { uv.at(0, i) = U(rng); });
        if (wall == Ghost::odd)
            for (int i = 0; i < 6; ++i) uv.at(0, {i, 0}) = 0; // odd fields vanish on their wall
        for (int j = -2; j < 8; ++j)
            for (int i = -2; i < 8; ++i) wv.at(0, {i, j}) = U(rng);
        fill_ghosts(uv, 0, r);
        double lhs = 0;
        for (int j = -2; j < 8; ++j)
            for (int i = -2; i < 8; ++i) lhs += uv.at(0, {i, j}) * wv.at(0, {i, j});
        sum_ghosts(wv, 0, r);
        double rhs = 0;
        for_each_node<2>(uv.n, [&](const Index<2>& i) { rhs += uv.at(0, i) * wv.at(0, i); });
        EXPECT_NEAR(lhs, rhs, test::round_off(1e-12)) << to_string(wall);
        EXPECT_EQ(wv.at(0, {-1, 2}), 0.0); // ghosts cleared
    }
}

/// The image of extended index i along one axis of n nodes, and its sign, by the rule of that side:
/// periodic i ± n, even / odd mirror about node 0 or n − 1 (odd: −1). The definition that
/// fill_ghosts applies axis by axis and sum_ghosts transposes.
std::pair<int, double> ghost_image(int i, int n, const std::array<Ghost, 2>& r) {
    if (i >= 0 && i < n) return {i, 1.0};
    const Ghost g = r[i < 0 ? 0 : 1];
    if (g == Ghost::periodic) return {i < 0 ? i + n : i - n, 1.0};
    return {i < 0 ? -i : 2 * (n - 1) - i, g == Ghost::odd ? -1.0 : 1.0};
}

TEST(MeshField, GhostFillAndSumIn3DMatchTheNodeByNodeDefinition) {
    // The 2D tests above cover the rules; this one covers 3D edges and corners, which fill_ghosts
    // and sum_ghosts reach in one pass per axis, against the definition node by node.
    // fill_ghosts: every ghost node (faces, edges, corners) equals Π_d sign_d · u(image), exactly.
    // sum_ghosts: every interior node equals the sum of sign · w over the extended nodes whose image
    // it is, and 0 on an odd wall; ghosts end at 0. Edges and corners reach their image in one fold
    // per axis, so the sums associate differently from this loop: 1e-14 on sums of |w| ≤ 1.
    auto g = Grid<3>::make({7, 6, 5}, {0, 0, 0}, {1, 1, 1}, {true, false, false}); // 7 x 7 x 6 nodes
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> U(-1, 1);
    const Ghost walls[] = {Ghost::even, Ghost::odd};
    for (int ghost : {1, 2, 3})
        for (Ghost y0 : walls)
            for (Ghost z1 : walls) {
                GhostRules<3> r{{{Ghost::periodic, Ghost::periodic}, {y0, Ghost::even}, {Ghost::odd, z1}}};
                MeshField<3> u(g, 1, ghost), w(g, 1, ghost);
                auto uv = u.view(), wv = w.view();
                for_each_node<3>(uv.n, [&](const Index<3>& i) { uv.at(0, i) = U(rng); });
                fill_ghosts(uv, 0, r);
                Index<3> i;
                MeshField<3> folded(g, 1, ghost);
                auto fv = folded.view();
                for (i[2] = -ghost; i[2] < uv.n[2] + ghost; ++i[2])
                    for (i[1] = -ghost; i[1] < uv.n[1] + ghost; ++i[1])
                        for (i[0] = -ghost; i[0] < uv.n[0] + ghost; ++i[0]) {
                            Index<3> m;
                            double sign = 1;
                            for (int d = 0; d < 3; ++d) {
                                const auto [j, sg] = ghost_image(i[d], uv.n[d], r[d]);
                                m[d] = j;
                                sign *= sg;
                            }
                            // The fold clears the nodes of an odd wall and drops what lands there.
                            bool on_odd_wall = false;
                            for (int d = 0; d < 3; ++d)
                                on_odd_wall = on_odd_wall || (r[d][0] == Ghost::odd && m[d] == 0) ||
                                              (r[d][1] == Ghost::odd && m[d] == uv.n[d] - 1);
                            if (m != i) {
                                ASSERT_EQ(uv.at(0, i), sign * uv.at(0, m))
                                    << "ghost " << ghost << " at " << i[0] << "," << i[1] << "," << i[2];
                            }
                            wv.at(0, i) = U(rng);
                            if (!on_odd_wall) fv.at(0, m) += sign * wv.at(0, i);
                        }
                sum_ghosts(wv, 0, r);
                for (i[2] = -ghost; i[2] < uv.n[2] + ghost; ++i[2])
                    for (i[1] = -ghost; i[1] < uv.n[1] + ghost; ++i[1])
                        for (i[0] = -ghost; i[0] < uv.n[0] + ghost; ++i[0]) {
                            bool inside = true;
                            for (int d = 0; d < 3; ++d) inside = inside && i[d] >= 0 && i[d] < uv.n[d];
                            const double want = inside ? fv.at(0, i) : 0.0;
                            ASSERT_NEAR(wv.at(0, i), want, test::round_off(1e-14)) // the fold's sums in another order
                                << "ghost " << ghost << " at " << i[0] << "," << i[1] << "," << i[2];
                        }
            }
}

TEST(MeshField, BadGhostRulesAreErrors) {
    auto g = Grid<1>::make({8}, {0}, {1}, {false});
    MeshField<1> f(g, 1, 2);
    EXPECT_THROW(fill_ghosts(f.view(), 0, GhostRules<1>{{{Ghost::periodic, Ghost::even}}}), Error);
    MeshField<1> tiny(Grid<1>::make({2}, {0}, {1}, {false}), 1, 4);
    EXPECT_THROW(sum_ghosts(tiny.view(), 0, GhostRules<1>{{{Ghost::even, Ghost::even}}}), Error);
    EXPECT_THROW(Grid<2>::make({1, 4}, {0, 0}, {1, 1}, {true, true}), Error);
}

namespace {
template <int D>
void check_binning(int threads, std::size_t n, const Grid<D>& g, typename Binning<D>::Key by = Binning<D>::Key::cell) {
    std::mt19937_64 rng(11);
    std::array<std::vector<real>, D> x;
    std::array<const real*, D> p;
    for (int d = 0; d < D; ++d) {
        std::uniform_real_distribution<double> U(g.lo[d], g.hi(d));
        x[d].resize(n);
        for (auto& v : x[d]) v = U(rng);
        if (n) x[d][0] = g.hi(d); // the upper boundary itself is inside
        p[d] = x[d].data();
    }
    Binning<D> b;
    // First the particles in reverse order, with that sort's permutation formed: the permutation
    // checked below must be formed anew for the second compute().
    std::array<std::vector<real>, D> rx;
    std::array<const real*, D> rp;
    for (int d = 0; d < D; ++d) rx[d].assign(x[d].rbegin(), x[d].rend()), rp[d] = rx[d].data();
    b.compute(g, rp, n, "Binning::compute", by);
    ASSERT_EQ(b.permutation().size(), n);
    test::with_threads(threads, [&] { b.compute(g, p, n, "Binning::compute", by); });
    // Oracle: std::stable_sort by linear cell (or nearest node) index.
    const bool nearest = by == Binning<D>::Key::nearest_node;
    auto key = [&](std::uint32_t i) {
        std::size_t k = 0, m = 1;
        for (int d = 0; d < D; ++d) {
            int c = int(std::floor((x[d][i] - g.lo[d]) / g.h[d] + (nearest ? 0.5 : 0.0)));
            if (nearest && g.periodic[d] && c == g.n[d]) c = 0;
            c = std::clamp(c, 0, g.n[d] - 1);
            k += c * m;
            m *= g.n[d];
        }
        return k;
    };
    std::vector<std::uint32_t> expect(n);
    std::iota(expect.begin(), expect.end(), 0u);
    std::stable_sort(expect.begin(), expect.end(), [&](auto a, auto c) { return key(a) < key(c); });
    for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(b.original_index(k), expect[k]) << "sorted particle " << k;
    ASSERT_TRUE(std::equal(expect.begin(), expect.end(), b.permutation().begin()));
    std::size_t covered = 0;
    for (auto t : b.tiles()) {
        covered += t.end - t.begin;
        for (auto i = t.begin; i < t.end; ++i) {
            const int slow = int(key(b.permutation()[i]) / (g.nodes() / g.n[D - 1]));
            EXPECT_EQ(slow / slab_thickness<D>(), t.slab);
        }
    }
    EXPECT_EQ(covered, n);
    EXPECT_EQ(b.cell_start().back(), n);
}
} // namespace

TEST(Binning, StableSortByCellAtOneAndTwoThreads) {
    for (int threads : {1, 2, 3, 7}) { // 3 and 7: chunks that do not split evenly
        check_binning<2>(threads, 0, Grid<2>::make({40, 37}, {-1, 0}, {1, 2}, {true, false}));
        check_binning<3>(threads, 2, Grid<3>::make({40, 30, 50}, {0, 0, 0}, {1, 1, 1}, {false, true, true}),
                         Binning<3>::Key::nearest_node); // fewer particles than threads
        check_binning<1>(threads, 5000, Grid<1>::make({4100}, {0}, {1}, {true}));
        check_binning<2>(threads, 20000, Grid<2>::make({40, 37}, {-1, 0}, {1, 2}, {true, false}));
        check_binning<3>(threads, 20000, Grid<3>::make({12, 10, 40}, {0, 0, 0}, {1, 1, 3}, {true, true, false}));
        // More cells than a bucket of the first pass (2^14): 4 buckets, the last one short; and
        // 5 of them, most cells empty.
        check_binning<3>(threads, 30000, Grid<3>::make({40, 30, 50}, {0, 0, 0}, {1, 1, 1}, {false, true, false}));
        check_binning<1>(threads, 3000, Grid<1>::make({70000}, {0}, {1}, {false}));
        // By nearest node (what the tuned kernels sort an unordered call by), periodic and not.
        check_binning<2>(threads, 20000, Grid<2>::make({40, 37}, {-1, 0}, {1, 2}, {true, false}),
                         Binning<2>::Key::nearest_node);
        check_binning<3>(threads, 30000, Grid<3>::make({40, 30, 50}, {0, 0, 0}, {1, 1, 1}, {false, true, false}),
                         Binning<3>::Key::nearest_node);
    }
}

TEST(Binning, ColumnsGoIntoSortedOrderAndBack) {
    // permute_column through the buckets' order is the permutation itself, both ways, at 1 and 2
    // threads: 3D, 5 buckets of 2^14 cells, particles in random order.
    const auto g = Grid<3>::make({40, 30, 60}, {0, 0, 0}, {1, 1, 2}, {true, false, true});
    const std::size_t n = 50000;
    std::mt19937_64 rng(7);
    std::array<std::vector<real>, 3> x;
    for (int d = 0; d < 3; ++d) {
        std::uniform_real_distribution<double> U(g.lo[d], g.hi(d));
        x[d].resize(n);
        for (auto& v : x[d]) v = U(rng);
    }
    std::vector<real> q(n), sorted(n), back(n), via(n);
    for (std::size_t i = 0; i < n; ++i) q[i] = real(i) + 0.25;
    for (int threads : {1, 2}) {
        Binning<3> b;
        test::with_threads(threads, [&] {
            b.compute(g, {x[0].data(), x[1].data(), x[2].data()}, n, "test", Binning<3>::Key::nearest_node);
            b.permute_column(q.data(), sorted.data(), via.data());
            b.permute_column(sorted.data(), back.data(), via.data(), true);
        });
        std::size_t in_place = 0, returned = 0;
        for (std::size_t k = 0; k < n; ++k) {
            in_place += sorted[k] == q[b.permutation()[k]];
            returned += back[k] == q[k];
        }
        EXPECT_EQ(in_place, n) << threads;
        EXPECT_EQ(returned, n) << threads;
    }
}

TEST(Binning, ParticleOutsideIsNamed) {
    auto g = Grid<2>::make({8, 8}, {0, 0}, {1, 1}, {true, false});
    std::vector<real> x{0.5, 0.2, 0.3}, y{0.5, 1.25, 0.1};
    Binning<2> b;
    try {
        b.compute(g, {x.data(), y.data()}, 3);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("particle 1 has x[1] = 1.25 outside the non-periodic domain [0, 1]"),
                  std::string::npos)
            << e.what();
    }
}

TEST(Isa, ForcedAndParsed) {
    EXPECT_EQ(parse_isa("avx2"), Isa::avx2);
    EXPECT_THROW(parse_isa("neon"), Error);
    const auto av = available_isas();
    ASSERT_FALSE(av.empty());
    for (Isa i : av) {
        ScopedIsa s(i);
        EXPECT_EQ(active_isa(), i);
    }
}
