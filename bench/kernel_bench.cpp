// Kernel throughput: <op>/<dim>d/<stencil>/<impl>/<set>, op ∈ {p2m, m2p, m2p3, remesh, remesh_split,
// sort, ghosts}, impl ∈ {simd, reference}, set ∈ {lattice, shuffled, walls}. 2D at 1024², 3D at 128³
// cells (smoke: 64², 16³).
//   lattice:  one particle per node in mesh order, moved by one advection step (< 1 cell) — what
//             every remeshed step looks like; periodic, so rows of 1024 / 128 nodes;
//   shuffled: the same particles in random order, without tiles: the tuned kernels bin them
//             (kernels::binning_pays), or with PMF_BENCH_UNBINNED=1 take them in this order (P2M
//             serially); `sort` measures the engine's binning that turns it back into tiles;
//   walls:    the lattice between walls (p2m, m2p, m2p3 with M'4): rows of 1025 / 129 nodes, no
//             multiple of the batch width, and particles that the step would carry out stopped
//             at the wall.
// remesh_split sweeps node fields (its particles are the nodes): lattice only. sort is the
// engine's binning alone (with the tuned key pass, as the kernels bin): stencil "cells", no
// reference twin.
// Counters: ns_per_particle (remesh_split: per node, all sweeps; ghosts: ns_per_node, per ghost
// node); p2m and m2p with the tuned kernels also scalar_share, the particles they took one at a
// time (P2MArgs / M2PArgs::one_by_one). floor/3d/mp4/*: floor_bench.cpp.
#include "bench_support.hpp"
#include "engine/binning.hpp"
#include "kernels/binning_keys.hpp"
#include "kernels/particle_mesh.hpp"
#include "kernels/reference/particle_mesh.hpp"
#include "kernels/reference/remesh_split.hpp"
#include "kernels/remesh.hpp"
#include "kernels/remesh_split.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>

using namespace pmf;
using pmf::bench::add;
using namespace pmf::kernels;

namespace {

struct Value : field::Vector<3> {
    static constexpr std::string_view label = "value";
};

template <int D>
Grid<D> bench_grid() {
    const int n = D == 2 ? (bench::smoke() ? 64 : 1024) : (bench::smoke() ? 16 : 128);
    return Grid<D>::periodic_box(n, 0.0, 1.0);
}

/// A particle set with positions and 3 value components, and its tiles.
template <int D>
struct Particles {
    Grid<D> grid;
    ParticleSet<D, Value> set;
    std::vector<TileRange> tiles;
};

enum class Set { lattice, shuffled, walls };

template <int D>
Particles<D>& particles(Set which) {
    static std::map<Set, std::unique_ptr<Particles<D>>> cache;
    auto& slot = cache[which];
    if (slot) return *slot;
    slot = std::make_unique<Particles<D>>();
    auto& P = *slot;
    P.grid = bench_grid<D>();
    if (which == Set::walls) { // the same cells, each axis between walls
        std::array<int, D> cells;
        std::array<double, D> lo, hi;
        std::array<bool, D> periodic{};
        for (int d = 0; d < D; ++d) cells[d] = P.grid.cells(d), lo[d] = P.grid.lo[d], hi[d] = P.grid.hi(d);
        P.grid = Grid<D>::make(cells, lo, hi, periodic);
    }
    const auto& g = P.grid;
    P.set.resize(g.nodes());
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> U(-1, 1);
    std::size_t p = 0;
    for_each_node<D>(g.n, [&](const Index<D>& i) {
        for (int d = 0; d < D; ++d) {
            // smooth displacement of up to 0.4 cells: one step at Lagrangian CFL ≈ 0.4
            double s = 0;
            for (int e = 0; e < D; ++e) s += std::sin(6.283185307179586 * (e + 1) * i[e] / g.n[e] + d);
            double x = g.x(d, i[d]) + 0.4 * g.h[d] * s / D;
            if (g.periodic[d]) x -= g.length(d) * std::floor((x - g.lo[d]) / g.length(d));
            else x = std::clamp(x, g.lo[d], g.hi(d));
            P.set.pos(d)[p] = real(x);
        }
        for (int c = 0; c < 3; ++c) P.set.template get<Value>(c)[p] = real(U(rng));
        ++p;
    });
    P.tiles = lattice_tiles(g);
    if (which == Set::shuffled) {
        std::vector<std::uint32_t> perm(P.set.size());
        for (std::uint32_t k = 0; k < perm.size(); ++k) perm[k] = k;
        std::shuffle(perm.begin(), perm.end(), rng);
        P.set.permute(perm);
        P.tiles.clear();
    }
    return P;
}

template <int D>
P2MArgs<D> p2m_args(Particles<D>& P, MeshField<D>& out, int ncomp) {
    P2MArgs<D> a;
    a.grid = P.grid;
    for (int d = 0; d < D; ++d) a.pos[d] = P.set.pos(d);
    a.count = P.set.size();
    a.ncomp = ncomp;
    for (int c = 0; c < ncomp; ++c) a.values[c] = P.set.template get<Value>(c);
    a.out = out.view();
    a.tiles = P.tiles;
    a.bin_unordered = !bench::unbinned();
    return a;
}

template <int D>
void bm_p2m(benchmark::State& st, std::string stencil, bool reference, Set set) {
    auto& P = particles<D>(set);
    MeshField<D> out(P.grid, 1, 6);
    auto a = p2m_args(P, out, 1);
    std::size_t one_by_one = 0;
    a.one_by_one = &one_by_one;
    bench::ItemTimer t;
    for (auto _ : st) {
        t.start();
        if (reference) kernels::reference::p2m(stencil, a);
        else kernels::p2m(stencil, a);
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_particle"] = t.ns_per(double(P.set.size()), st);
    if (!reference) st.counters["scalar_share"] = double(one_by_one) / double(P.set.size());
}

template <int D>
void bm_m2p(benchmark::State& st, std::string stencil, bool reference, Set set, int ncomp) {
    auto& P = particles<D>(set);
    MeshField<D> in(P.grid, ncomp, 6);
    for (int c = 0; c < ncomp; ++c) {
        for (std::size_t k = 0; k < in.storage_size(); ++k) in.storage(c)[k] = real(std::sin(0.001 * k + c));
        fill_ghosts(in.view(), c, ghost_rules(P.grid));
    }
    std::vector<std::vector<real>> out(ncomp, std::vector<real>(P.set.size()));
    M2PArgs<D> a;
    a.grid = P.grid;
    for (int d = 0; d < D; ++d) a.pos[d] = P.set.pos(d);
    a.count = P.set.size();
    a.ncomp = ncomp;
    a.in = in.view();
    for (int c = 0; c < ncomp; ++c) a.out[c] = out[c].data();
    a.bin_unordered = !bench::unbinned();
    std::size_t one_by_one = 0;
    a.one_by_one = &one_by_one;
    bench::ItemTimer t;
    for (auto _ : st) {
        t.start();
        if (reference) kernels::reference::m2p(stencil, a);
        else kernels::m2p(stencil, a);
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_particle"] = t.ns_per(double(P.set.size()), st);
    if (!reference) st.counters["scalar_share"] = double(one_by_one) / double(P.set.size());
}

/// Tensor remesh of the 3-component lattice: P2M of the three fields, ghost folding, new particles.
template <int D>
void bm_remesh(benchmark::State& st, std::string stencil, bool reference, bool shuffled) {
    auto& P = particles<D>(shuffled ? Set::shuffled : Set::lattice);
    ParticleSet<D, Value> work_set = P.set;
    MeshField<D> work(P.grid, 3, 6);
    std::vector<GhostRules<D>> rules(3, ghost_rules(P.grid));
    std::vector<TileRange> tiles;
    remesh(work_set, P.tiles, work, rules, RemeshOptions{stencil, std::nullopt}, tiles); // warm-up
    bench::ItemTimer t;
    for (auto _ : st) {
        st.PauseTiming();
        work_set = P.set;
        st.ResumeTiming();
        t.start();
        if (reference) {
            work.fill_zero();
            auto a = p2m_args(P, work, 3);
            a.tiles = {};
            kernels::reference::p2m(stencil, a);
            for (int c = 0; c < 3; ++c) sum_ghosts(work.view(), c, rules[c]);
            const auto counts = count_kept_nodes(work.view(), 3, std::nullopt);
            std::array<real*, D> pos;
            for (int d = 0; d < D; ++d) pos[d] = work_set.pos(d);
            std::array<real*, max_fields> vals{};
            for (int c = 0; c < 3; ++c) vals[c] = work_set.template get<Value>(c);
            RemeshReport r;
            nodes_to_particles(P.grid, work.view(), 3, std::nullopt, counts, pos, vals, tiles, r);
        } else {
            remesh(work_set, P.tiles, work, rules, RemeshOptions{stencil, std::nullopt}, tiles);
        }
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_particle"] = t.ns_per(double(P.set.size()), st);
}

/// Directional splitting: one sweep per axis (x, y[, z]) of a scalar, displacement ≈ one step.
template <int D>
void bm_remesh_split(benchmark::State& st, std::string stencil, bool reference) {
    const auto g = bench_grid<D>();
    MeshField<D> q(g, 1, 0), disp(g, D, 0);
    for_each_node<D>(g.n, [&](const Index<D>& i) {
        double s = 0;
        for (int e = 0; e < D; ++e) s += std::sin(6.283185307179586 * (e + 1) * i[e] / g.n[e]);
        q.view().at(0, i) = real(1 + 0.5 * s);
        for (int d = 0; d < D; ++d) disp.view().at(d, i) = real(0.4 * std::cos(s + d));
    });
    bench::ItemTimer t;
    for (auto _ : st) {
        t.start();
        for (int axis = 0; axis < D; ++axis) {
            SweepArgs<D> a;
            a.q = q.view();
            a.axis = axis;
            a.disp = disp.view();
            a.disp.data = disp.view().comp(axis);
            a.rules[0] = {Ghost::periodic, Ghost::periodic};
            if (reference) kernels::reference::remesh_sweep(stencil, a);
            else kernels::remesh_sweep(stencil, a);
        }
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_particle"] = t.ns_per(double(g.nodes()), st);
}

/// Ghost fill (before M2P) or fold (after P2M) of one component with the M'4 layers (reach + 1 = 3),
/// on the periodic bench grid or with walls along the last axis (even below, odd above); the counter
/// is per ghost node.
template <int D>
void bm_ghosts(benchmark::State& st, bool sum, bool walls) {
    const auto g = bench_grid<D>();
    const int layers = kernels::mesh_ghost_layers("mp4");
    MeshField<D> f(g, 1, layers);
    GhostRules<D> r = ghost_rules(g);
    if (walls) r[D - 1] = {Ghost::even, Ghost::odd};
    for_each_node<D>(g.n, [&](const Index<D>& i) { f.view().at(0, i) = real(1 + i[0] % 7); });
    double ghost_nodes = 1, interior = 1;
    for (int d = 0; d < D; ++d) {
        ghost_nodes *= g.n[d] + 2 * layers;
        interior *= g.n[d];
    }
    ghost_nodes -= interior;
    bench::ItemTimer t;
    for (auto _ : st) {
        t.start();
        if (sum) sum_ghosts(f.view(), 0, r, layers);
        else fill_ghosts(f.view(), 0, r);
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_node"] = t.ns_per(ghost_nodes, st);
}

/// Binning (counting sort by cell) + applying the permutation to the 3 + D columns.
template <int D>
void bm_sort(benchmark::State& st, bool shuffled) {
    auto& P = particles<D>(shuffled ? Set::shuffled : Set::lattice);
    ParticleSet<D, Value> s = P.set;
    Binning<D> b;
    const auto keys = kernels::tuned_bin_keys<D>(active_isa());
    b.sort(P.grid, s, keys); // warm-up: buffers and scratch allocated once, as in a run
    bench::ItemTimer t;
    for (auto _ : st) {
        st.PauseTiming();
        s = P.set;
        st.ResumeTiming();
        t.start();
        b.sort(P.grid, s, keys);
        benchmark::ClobberMemory();
        t.stop();
    }
    st.counters["ns_per_particle"] = t.ns_per(double(P.set.size()), st);
}

template <int D>
void register_dim() {
    const std::string dd = std::to_string(D) + "d/";
    for (std::string s : {"cic", "mp4", "lambda42", "lambda64"})
        for (bool ref : {false, true}) {
            const std::string impl = ref ? "/reference" : "/simd";
            for (Set set : {Set::lattice, Set::shuffled, Set::walls}) {
                if (set == Set::walls && s != "mp4") continue;
                const std::string name =
                    set == Set::lattice ? "/lattice" : set == Set::shuffled ? "/shuffled" : "/walls";
                add("p2m/" + dd + s + impl + name, [=](benchmark::State& st) { bm_p2m<D>(st, s, ref, set); });
                add("m2p/" + dd + s + impl + name, [=](benchmark::State& st) { bm_m2p<D>(st, s, ref, set, 1); });
                add("m2p3/" + dd + s + impl + name, [=](benchmark::State& st) { bm_m2p<D>(st, s, ref, set, 3); });
            }
            for (bool shuffled : {false, true})
                add("remesh/" + dd + s + impl + (shuffled ? "/shuffled" : "/lattice"),
                    [=](benchmark::State& st) { bm_remesh<D>(st, s, ref, shuffled); });
            add("remesh_split/" + dd + s + impl + "/lattice", [=](benchmark::State& st) { bm_remesh_split<D>(st, s, ref); });
        }
    for (bool sum : {false, true})
        for (bool walls : {false, true})
            add(std::string("ghosts/") + dd + (sum ? "sum" : "fill") + (walls ? "/walls" : "/periodic"),
                [=](benchmark::State& st) { bm_ghosts<D>(st, sum, walls); });
    for (bool shuf : {false, true})
        add("sort/" + dd + "cells/simd" + (shuf ? "/shuffled" : "/lattice"), [=](benchmark::State& st) { bm_sort<D>(st, shuf); });
}

} // namespace

#ifdef PMF_BENCH_FLOOR
namespace pmf::bench {
void register_floor(); // floor_bench.cpp
}
#endif

int main(int argc, char** argv) {
    register_dim<2>();
    register_dim<3>();
#ifdef PMF_BENCH_FLOOR
    bench::register_floor();
#endif
    return bench::run(argc, argv);
}
