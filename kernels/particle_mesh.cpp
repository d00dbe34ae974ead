#include "kernels/particle_mesh.hpp"

#include "kernels/binning_keys.hpp"
#include "kernels/isa_dispatch.hpp"
#include "kernels/stencil_dispatch.hpp"

#include "engine/aligned_buffer.hpp"
#include "engine/binning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

namespace pmf::kernels {

int mesh_ghost_layers(std::string_view stencil, std::string_view where) {
    return dispatch_stencil(stencil, []<class S>() { return reach<S> + 1; }, where);
}

namespace {

template <int D, class V>
void check_mesh(std::string_view stencil, const Grid<D>& g, const V& v, int ncomp, std::string_view where) {
    const int need = mesh_ghost_layers(stencil, where);
    require(v.data != nullptr, where, "mesh view is empty");
    require(ncomp >= 1 && ncomp <= max_fields, where, "ncomp = ", ncomp, " (allowed 1..", max_fields, ")");
    require(v.ncomp >= ncomp, where, "mesh has ", v.ncomp, " components, ", ncomp, " requested");
    for (int d = 0; d < D; ++d)
        require(v.n[d] == g.n[d], where, "mesh axis ", d, " has ", v.n[d], " nodes but the grid has ", g.n[d]);
    require(v.ghost >= need, where, "stencil '", stencil, "' needs ", need, " ghost layers, the mesh has ", v.ghost);
}

} // namespace

template <int D>
void check_args(std::string_view stencil, const P2MArgs<D>& a, std::string_view where) {
    check_mesh(stencil, a.grid, a.out, a.ncomp, where);
    for (int d = 0; d < D; ++d) require(a.count == 0 || a.pos[d], where, "position ", d, " is null");
    for (int c = 0; c < a.ncomp; ++c) require(a.count == 0 || a.values[c], where, "values[", c, "] is null");
    check_tiles(a.tiles, a.count, slab_count(a.grid), std::string(where).c_str());
    std::size_t covered = 0;
    for (const auto& t : a.tiles) covered += t.end - t.begin;
    require(a.tiles.empty() || covered == a.count, where, "tiles cover ", covered, " of ", a.count, " particles");
}

template <int D>
void check_args(std::string_view stencil, const M2PArgs<D>& a, std::string_view where) {
    check_mesh(stencil, a.grid, a.in, a.ncomp, where);
    for (int d = 0; d < D; ++d) require(a.count == 0 || a.pos[d], where, "position ", d, " is null");
    for (int c = 0; c < a.ncomp; ++c) require(a.count == 0 || a.out[c], where, "out[", c, "] is null");
}

namespace {

/// Scratch of p2m kept between calls (per calling thread).
struct Scratch {
    std::vector<std::uint8_t> deferred;
    std::vector<std::uint32_t> tile_deferred;
};
thread_local Scratch t_scratch;

} // namespace

template <int D>
[[noreturn]] void fail_outside(std::string_view where, const Grid<D>& g,
                               const std::type_identity_t<std::array<const real*, D>>& pos, std::size_t p) {
    int axis = 0; // the first axis outside, as Binning::compute names it
    for (int d = D - 1; d >= 0; --d)
        if (!(pos[d][p] >= real(g.lo[d]) && pos[d][p] <= real(g.hi(d)))) axis = d;
    fail(where, "particle ", p, " has x[", axis, "] = ", pos[axis][p], " outside the ",
         g.periodic[axis] ? "periodic" : "non-periodic", " domain [", g.lo[axis], ", ", g.hi(axis), "]");
}

template <int D>
bool binning_pays(std::string_view stencil, int ncomp, const Grid<D>& g,
                  const std::type_identity_t<std::array<const real*, D>>& pos, std::size_t count) {
    constexpr std::size_t most = std::numeric_limits<std::uint32_t>::max() - 1; // Binning's indices
    if (count < bin_min_count || g.nodes() > 8 * count || count > most || g.nodes() > most) return false;
    struct Shape {
        int support;
        double offset;
    };
    const Shape st = dispatch_stencil(stencil, []<class S>() { return Shape{S::support, cell_offset<S>}; }, "binning_pays");
    int nodes = ncomp;
    for (int d = 0; d < D; ++d) nodes *= st.support;
    if (nodes < bin_min_nodes) return false;
    // Index (x fastest) of the cell as the kernels locate a particle (shift = their cell offset)
    // or as Binning sorts it (0: Key::cell, ½: Key::nearest_node); outside the domain: clamped.
    const auto key = [&](std::size_t p, double shift) {
        std::int64_t k = 0, m = 1;
        for (int d = 0; d < D; ++d) {
            const int past_end = shift > 0 && g.periodic[d] ? 0 : g.n[d] - 1; // as Binning::compute
            k += axis_cell((double(pos[d][p]) - g.lo[d]) / g.h[d] + shift, g.n[d], past_end) * m;
            m *= g.n[d];
        }
        return k;
    };
    // Steps back by more than 4 cells: none in a sorted set, whatever its density, about half
    // the pairs of a shuffled one. Steps ahead by more than 4 + 2 · (cells a particle): a row at
    // each step in y-fastest order, and here and there the gaps of a sorted set.
    const std::int64_t ahead = 4 + 2 * std::int64_t((g.nodes() + count - 1) / count);
    constexpr int W = bin_batch;
    // The batches at the fractional parts of j·φ (golden ratio), on multiples of W as the kernels'
    // batches. Evenly spaced samples fell on the ends of rows where count is a power of two (128³:
    // every one at a row's last particle). Their lines are requested first, all at once: one
    // miss after the other, the samples cost a 128³ m2p3 1.2 % of its time (perf, cpu-clock).
    const std::size_t samples = bin_sample_count(count);
    std::array<std::size_t, bin_samples> at;
    for (std::size_t j = 0; j < samples; ++j) {
        const double u = double(j) * 0.6180339887498949;
        at[j] = std::size_t((u - std::floor(u)) * double(count / W)) * W;
        for (int d = 0; d < D; ++d) __builtin_prefetch(pos[d] + at[j], 0, 0);
    }
    std::array<double, D> inv_h; // the kernels' cell, (x − lo)·(1/h) (Geometry), not a division a lane
    for (int d = 0; d < D; ++d) inv_h[d] = 1.0 / g.h[d];
    std::size_t gains = 0;
    for (std::size_t j = 0; j < samples; ++j) {
        const std::size_t b = at[j];
        // (a) Vector-shaped as the kernels take a batch (BatchLocation::shape): per axis the
        // lanes' cells (less the lane along x) within bin_max_spread of each other, a periodic
        // axis' cells taken modulo n next to lane 0's. The cell is the kernels' (shifted by the
        // stencil's cell offset, −1 … n at the domain's faces), not Binning's axis_cell, clamped
        // into 0 … n − 1.
        bool vector = true;
        for (int d = 0; d < D && vector; ++d) {
            const auto cell = [&](int l) {
                const double s = (double(pos[d][b + l]) - g.lo[d]) * inv_h[d] + st.offset;
                const double c = s >= -1 ? std::floor(std::min(s, double(g.n[d]))) : -1; // NaN: −1
                return std::int64_t(c) - (d == 0 ? l : 0);
            };
            const std::int64_t c0 = cell(0), n = g.n[d];
            std::int64_t lo = 0, hi = 0;
            for (int l = 1; l < W; ++l) {
                std::int64_t e = cell(l) - c0;
                if (g.periodic[d]) e = e > n / 2 ? e - n : (e < -n / 2 ? e + n : e);
                lo = std::min(lo, e), hi = std::max(hi, e);
            }
            vector = hi - lo <= bin_max_spread;
        }
        if (vector) continue;
        // (b) Out of order, so that the binning would change the batch: somewhere a step back by
        // both keys (a set sorted by either, clustered or sparse, has none), or every step far
        // ahead by either (y fastest: a row each by nearest node, where a lattice's cells step
        // 0, 1 or 2 rows). A sorted set's gaps ahead fill a whole batch only where 8 particles in
        // a row lie farther apart than 4 + 2 · (cells a particle).
        std::int64_t cell_key[W], node_key[W]; // each lane's two keys, once
        for (int l = 0; l < W; ++l) cell_key[l] = key(b + l, 0), node_key[l] = key(b + l, 0.5);
        bool back = false, all_ahead = true;
        for (int l = 0; l + 1 < W; ++l) {
            const std::int64_t by_cell = cell_key[l + 1] - cell_key[l], by_node = node_key[l + 1] - node_key[l];
            back = back || (by_cell < -4 && by_node < -4);
            all_ahead = all_ahead && (by_cell > ahead || by_node > ahead);
        }
        gains += back || all_ahead;
    }
    return 4 * gains > samples;
}

namespace {

/// What an untiled call that bins keeps between calls (per calling thread): the binning and the
/// sorted copies of positions, values (P2M) or results (M2P), in columns of `stride` reals.
template <int D>
struct Binned {
    Binning<D> bin;
    AlignedBuffer<real> columns;
    std::size_t stride = 0;

    real* column(int k) { return columns.data() + std::size_t(k) * stride; }
};
template <int D>
Binned<D>& binned() {
    thread_local Binned<D> b;
    return b;
}

/// The calling thread's Binned, with the call's particles binned by nearest node (a particle
/// outside is an error from `where`) and their positions sorted into columns 0 … D − 1; columns
/// D … D + extra − 1 are free and column D + extra is the way through (Binning::permute_column).
template <int D>
Binned<D>& bin_positions(const Grid<D>& g, const std::type_identity_t<std::array<const real*, D>>& pos, std::size_t count, int extra,
                         std::string_view where, Isa isa) {
    Binned<D>& s = binned<D>();
    s.bin.compute(g, pos, count, where, Binning<D>::Key::nearest_node, tuned_bin_keys<D>(isa));
    constexpr std::size_t line = 64 / sizeof(real);
    s.stride = (count + line - 1) / line * line;
    const std::size_t need = s.stride * std::size_t(D + extra + 1);
    if (need > s.columns.size()) s.columns.reset(need);
    for (int d = 0; d < D; ++d) s.bin.permute_column(pos[d], s.column(d), s.column(D + extra));
    return s;
}

} // namespace

void release_binning_scratch() {
    binned<1>() = {};
    binned<2>() = {};
    binned<3>() = {};
}

namespace {

template <int D>
std::size_t run_p2m(int id, const P2MArgs<D>& a, Isa isa) {
    Scratch& s = t_scratch;
    if (s.deferred.size() < a.count) s.deferred.resize(a.count, 0); // kept zero by the kernel
    s.tile_deferred.assign(a.tiles.size(), 0);
    const P2MScratch scratch{s.deferred.data(), s.tile_deferred.data()};
    return dispatch_isa<P2MKernel, D>(isa, [&]<class K>() { return K::p2m(id, a, scratch); });
}

} // namespace

template <int D>
void p2m(std::string_view stencil, const P2MArgs<D>& a, Isa isa) {
    check_args(stencil, a, "p2m");
    const int id = stencil_id(stencil, "p2m");
    std::size_t bad = no_particle;
    if (a.tiles.empty() && a.bin_unordered && binning_pays(stencil, a.ncomp, a.grid, a.pos, a.count)) {
        // Sorted copies of positions and values, deposited in the binning's tiles.
        Binned<D>& s = bin_positions(a.grid, a.pos, a.count, a.ncomp, "p2m", isa);
        P2MArgs<D> b = a;
        for (int d = 0; d < D; ++d) b.pos[d] = s.column(d);
        for (int c = 0; c < a.ncomp; ++c) {
            s.bin.permute_column(a.values[c], s.column(D + c), s.column(D + a.ncomp));
            b.values[c] = s.column(D + c);
        }
        b.tiles = s.bin.tiles();
        bad = run_p2m(id, b, isa);
        if (bad != no_particle) bad = s.bin.original_index(bad);
    } else {
        bad = run_p2m(id, a, isa);
    }
    if (bad != no_particle) fail_outside<D>("p2m", a.grid, a.pos, bad);
}
template <int D>
void p2m(std::string_view stencil, const P2MArgs<D>& a) {
    p2m(stencil, a, active_isa());
}
template <int D>
void m2p(std::string_view stencil, const M2PArgs<D>& a, Isa isa) {
    check_args(stencil, a, "m2p");
    const int id = stencil_id(stencil, "m2p");
    const auto run = [&](const M2PArgs<D>& b) {
        return dispatch_isa<M2PKernel, D>(isa, [&]<class K>() { return K::m2p(id, b); });
    };
    std::size_t bad = no_particle;
    if (a.bin_unordered && binning_pays(stencil, a.ncomp, a.grid, a.pos, a.count)) {
        // Sorted copies of the positions, results in sorted order, scattered back.
        Binned<D>& s = bin_positions(a.grid, a.pos, a.count, a.ncomp, "m2p", isa);
        M2PArgs<D> b = a;
        for (int d = 0; d < D; ++d) b.pos[d] = s.column(d);
        for (int c = 0; c < a.ncomp; ++c) b.out[c] = s.column(D + c);
        bad = run(b);
        if (bad != no_particle) bad = s.bin.original_index(bad);
        else
            for (int c = 0; c < a.ncomp; ++c) s.bin.permute_column(b.out[c], a.out[c], s.column(D + a.ncomp), true);
    } else {
        bad = run(a);
    }
    if (bad != no_particle) fail_outside<D>("m2p", a.grid, a.pos, bad);
}
template <int D>
void m2p(std::string_view stencil, const M2PArgs<D>& a) {
    m2p(stencil, a, active_isa());
}

namespace {
template <int D>
bool takes_scattered(std::string_view stencil, int ncomp, Isa isa, int most, std::string_view where) {
    const int nodes = dispatch_stencil(stencil, []<class S>() { return stencil_nodes<S, D>; }, where);
    return isa == Isa::avx512 && std::is_same_v<real, double> && nodes * ncomp <= most;
}
} // namespace

template <int D>
bool m2p_gathers_scattered(std::string_view stencil, int ncomp, Isa isa) {
    return takes_scattered<D>(stencil, ncomp, isa, m2p_gather_nodes, "m2p_gathers_scattered");
}
template <int D>
bool p2m_scatters_scattered(std::string_view stencil, int ncomp, Isa isa) {
    return takes_scattered<D>(stencil, ncomp, isa, p2m_scatter_nodes, "p2m_scatters_scattered");
}

#define PMF_INSTANTIATE(D)                                                                                   \
    template bool m2p_gathers_scattered<D>(std::string_view, int, Isa);                                    \
    template bool p2m_scatters_scattered<D>(std::string_view, int, Isa);                                   \
    template bool binning_pays<D>(std::string_view, int, const Grid<D>&, const std::array<const real*, D>&,    \
                                  std::size_t);                                                          \
    template void check_args<D>(std::string_view, const P2MArgs<D>&, std::string_view);                    \
    template void fail_outside<D>(std::string_view, const Grid<D>&, const std::array<const real*, D>&,      \
                                  std::size_t);                                                              \
    template void check_args<D>(std::string_view, const M2PArgs<D>&, std::string_view);                    \
    template void p2m<D>(std::string_view, const P2MArgs<D>&, Isa);                                        \
    template void p2m<D>(std::string_view, const P2MArgs<D>&);                                             \
    template void m2p<D>(std::string_view, const M2PArgs<D>&, Isa);                                        \
    template void m2p<D>(std::string_view, const M2PArgs<D>&);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

} // namespace pmf::kernels
