// Particle → mesh (P2M) and mesh → particle (M2P) interpolation of scalar and vector fields.
//
//   P2M:  f(x_m) += Σ_p q_p W((x_m − x_p)/h),   W = Π_d w(·)  (tensor product of the 1D stencil)
//   M2P:  q_p     = Σ_m f(x_m) W((x_m − x_p)/h)
// with the stencils of kernels/stencil.hpp. P2M accumulates into the ghost-extended target: call
// sum_ghosts() afterwards to fold periodic / mirror images (remesh() does both). M2P reads ghosts:
// call fill_ghosts() first.
//
// Tuned implementation (particle_mesh_impl.hpp): SIMD over W consecutive particles; when they sit in
// consecutive x-cells of one row — the lattice that remeshing leaves (DESIGN.md §2.6) — a row's
// contributions are formed in registers and written with unaligned vector loads/stores. Where the
// lanes' cells depart from a lattice by up to 2 cells per axis (the displacement varies inside the
// batch), they share one footprint s + spread nodes wide per axis with each lane's weights at its
// own offset; beyond that, a scalar path. P2M runs tiles (slabs) in two colours, without atomics or
// per-thread grid copies, so the result is bitwise identical for any thread count. Reference:
// kernels/reference/particle_mesh.hpp.
#pragma once
#include "engine/isa.hpp"
#include "engine/mesh.hpp"
#include "engine/tiling.hpp"

#include <array>
#include <span>
#include <string_view>

namespace pmf::kernels {

inline constexpr int max_fields = 9;

template <int D>
struct P2MArgs {
    Grid<D> grid;                              ///< geometry of the target
    std::array<const real*, D> pos{};          ///< particle positions
    std::size_t count = 0;                     ///< number of particles
    int ncomp = 1;                             ///< fields deposited (sharing one weight evaluation)
    std::array<const real*, max_fields> values{}; ///< values[c][p]
    MeshView<D> out;                           ///< ncomp components, ghosts ≥ reach + 1; accumulated into
    std::span<const TileRange> tiles;          ///< particle tiles (Binning or lattice_tiles); empty: see below
    std::size_t* one_by_one = nullptr;         ///< tuned kernels, if set: particles taken one at a time
    /// Tuned kernels, without tiles: bin the particles first where they are out of cell order
    /// (binning_pays); otherwise, and with false, one serial range in the given order.
    bool bin_unordered = true;
};

template <int D>
struct M2PArgs {
    Grid<D> grid;
    std::array<const real*, D> pos{};
    std::size_t count = 0;
    int ncomp = 1;
    MeshView<D> in;                            ///< ncomp components with filled ghosts
    std::array<real*, max_fields> out{};       ///< out[c][p] (assigned)
    std::size_t* one_by_one = nullptr;         ///< tuned kernels, if set: particles taken one at a time
    /// Tuned kernels: bin the particles first where they are out of cell order (binning_pays).
    bool bin_unordered = true;
};

/// Whether the tuned kernels bin an untiled call's particles before they run (P2MArgs /
/// M2PArgs::bin_unordered). Particles in random order make every batch a scalar one and every
/// stencil row a random access to the mesh; sorted by nearest node, a permuted lattice is a
/// lattice again and the P2M runs in tiles on the threads. The kernels then sort (pmf::Binning,
/// Key::nearest_node), gather the positions and values into scratch kept by the calling thread
/// ((D + ncomp + 1) reals a particle), run on the sorted copy and (M2P) scatter the results
/// back: the values are those of the sorted
/// set, which the comparisons with the reference see as any other order. The test depends on the
/// call only, not on the threads (the same particles are binned or not on any thread count):
///   - at least bin_min_count particles, and no more than 8 cells a particle (the binning's cost
///     grows with the cells);
///   - at least bin_min_nodes mesh nodes a particle over the components (support^D · ncomp): below
///     that the random accesses cost less than the binning. One thread, medians of 3, shuffled
///     2D CIC at git 38c9984 built with bin_min_nodes = 4: p2m 10.6 ns in the given order, 14.4
///     binned; m2p 9.0 and 13.4 (`--benchmark_filter='^(p2m|m2p)/2d/cic/simd/shuffled'`, with
///     PMF_BENCH_UNBINNED=1 for the given order). 3D CIC, 8 nodes: p2m 26.4 and 19.6 (README);
///   - more than a quarter of bin_sample_count(count) batches of bin_batch consecutive particles (at j·φ mod 1
///     of the set, on multiples of bin_batch) that the binning would gain on: (a) no vector batch,
///     approximately as the kernels locate it (the lanes' cells, less the lane along x, spread
///     over more than bin_max_spread cells on some axis, a periodic axis taken modulo its cells;
///     the kernels' own limits depend on the ISA's width and the stencil), and (b) out of order
///     by the keys, the cell index (x fastest) and the nearest node's: somewhere in the batch a
///     step back by more than 4 by both, or every step ahead by more than 4 + 2 · (cells a
///     particle) by either (y-fastest order).
///     A lattice in mesh order, moved smoothly, has few: its batches are lattices or spreads,
///     which the kernels take as vectors, and those that are not mostly step forward (a row's
///     end) or back by one key only (the periodic seam). An all-spread one
///     (every batch two groups a row apart, half its consecutive pairs a row back or ahead) is
///     left as it is. A set sorted by cell or by node, clustered or sparse, or a lattice of short
///     rows in mesh order, has no step back. A shuffled set, or one in y-fastest order, has
///     nearly only such batches.
inline constexpr std::size_t bin_min_count = 1024, bin_samples = 256;
inline constexpr int bin_min_nodes = 8, bin_batch = 8, bin_max_spread = 2;
/// The batches binning_pays samples: one in 64 of the set's batches, at least 16 and at most
/// bin_samples (256 from 131072 particles). A sample costs about 50 ns (a scalar pass over its 8
/// particles); a fixed 256 cost a 4096-particle M2P more than the M2P itself
/// (PMF_BENCH_SMOKE=1, m2p/2d/mp4/simd/lattice: 5.83 ns a particle against 2.44 with
/// bin_unordered = false). A shuffled set's batches nearly all gain and a sorted set's nearly
/// none, so a quarter of 16 still tells them apart.
constexpr std::size_t bin_sample_count(std::size_t count) {
    const std::size_t n = count / bin_batch / 64;
    return n < 16 ? 16 : n > bin_samples ? bin_samples : n;
}
template <int D>
bool binning_pays(std::string_view stencil, int ncomp, const Grid<D>& g,
                  const std::type_identity_t<std::array<const real*, D>>& pos, std::size_t count);

/// The tuned M2P takes a batch of particles in scattered cells (inside the domain, neither a
/// lattice nor a spread: a set in random order that it does not bin) by gathering each stencil
/// node for the W lanes at once (vgatherqpd), where the other ISAs take its particles one by one:
/// on AVX-512 in double, for support^D · ncomp ≤ m2p_gather_nodes. One thread, same-run minima of
/// 3, with PMF_BENCH_UNBINNED=1 (given order): m2p/2d/cic 9.53 → 5.30 ns, m2p/3d/cic 23.5 → 16.2,
/// m2p3/2d/cic 41.8 → 31.1, m2p/2d/mp4 14.7 → 13.0; beyond it the gathers lose (m2p3/2d/mp4, 48
/// nodes: 65.9 → 95.4).
inline constexpr int m2p_gather_nodes = 16;
template <int D>
bool m2p_gathers_scattered(std::string_view stencil, int ncomp, Isa isa);
/// The same for the tuned P2M, by a gather, the contributions and a scatter (vscatterqpd) per
/// node, for support^D · ncomp ≤ p2m_scatter_nodes, and where no two lanes of the batch share
/// their first node (else one by one). Same-run minima of 3, PMF_BENCH_UNBINNED=1: p2m/2d/cic
/// 10.8 → 7.8 ns, p2m/3d/cic 29.3 → 23.5; built with the bound at 16, p2m/2d/mp4 lost (15.5 →
/// 20.5).
inline constexpr int p2m_scatter_nodes = 8;
template <int D>
bool p2m_scatters_scattered(std::string_view stencil, int ncomp, Isa isa);

/// Frees what the binned calls of the calling thread keep between calls: about (D + ncomp + 1)
/// reals and 6 32-bit integers a particle, plus one integer a cell (128³, m2p3: 168 MiB).
void release_binning_scratch();

/// Where the tuned kernels cut their W-lane batches by rows. With particles one per node (count =
/// nodes, as remeshing leaves them, x fastest) on rows of n_x nodes that are no multiple of W (the
/// nodes between walls: 129 in 3D), a batch of W consecutive particles spans the end of one row in
/// every n_x / W; neither lattice nor spread, it goes to the scalar path. Where rows are short (up
/// to 32 batches) the kernels then run their batches row by row, each row's n_x mod W last
/// particles one by one (M2P by rows; P2M in tiles of whole rows). Longer rows keep the batches at
/// multiples of W: one row-spanning batch in 2D's 1025-node rows is 0.8 % of them, and batches
/// started at a row's start load across cache lines (m2p3/2d/mp4/walls was 20 % slower by rows,
/// m2p3/3d/mp4/walls 16 % faster: same-run minima of 4). Returns n_x, or 0 for batches at multiples
/// of W. The cut changes no M2P value; P2M sums in another (fixed) order.
template <int D>
std::size_t lattice_row_length(const Grid<D>& g, std::size_t count, int W) {
    const std::size_t L = std::size_t(g.n[0]), w = std::size_t(W);
    return D >= 2 && count == g.nodes() && L % w != 0 && L >= w && L <= 32 * w ? L : 0;
}

/// Tuned kernels, on the active ISA (or `isa`). With `one_by_one` set, they store there how many
/// particles of the call went through the scalar path (neither lattice nor spread batch, row tails,
/// particles deferred out of their slab's band) instead of a vector batch.
template <int D>
void p2m(std::string_view stencil, const P2MArgs<D>& args);
template <int D>
void p2m(std::string_view stencil, const P2MArgs<D>& args, Isa isa);
template <int D>
void m2p(std::string_view stencil, const M2PArgs<D>& args);
template <int D>
void m2p(std::string_view stencil, const M2PArgs<D>& args, Isa isa);

/// Ghost layers that P2M with this stencil may write into and that M2P reads (reach + 1: a particle
/// at x = hi, or a lattice lane unwrapped across a periodic seam): what a P2M target or an M2P
/// source needs (both check it), and all that sum_ghosts has to fold after a P2M on a zeroed mesh.
/// An unknown stencil is a pmf::Error naming `where`.
int mesh_ghost_layers(std::string_view stencil, std::string_view where = "mesh_ghost_layers");

/// Per-ISA kernels behind p2m()/m2p(), defined in particle_mesh_impl.hpp. They take a validated
/// stencil index and caller-owned scratch, and return the first particle outside the domain (or
/// no_particle), so that per-ISA code needs no allocation and no exception machinery.
inline constexpr std::size_t no_particle = ~std::size_t(0);
struct P2MScratch {
    std::uint8_t* deferred = nullptr;       ///< one byte per particle, zero on entry and on exit
    std::uint32_t* tile_deferred = nullptr; ///< one counter per tile, zero on entry
};
template <Isa I, int D>
struct P2MKernel {
    static std::size_t p2m(int stencil, const P2MArgs<D>& a, const P2MScratch& s);
};
template <Isa I, int D>
struct M2PKernel {
    static std::size_t m2p(int stencil, const M2PArgs<D>& a);
};

/// Argument checks shared by the tuned and reference kernels (throw pmf::Error naming `where`).
template <int D>
void check_args(std::string_view stencil, const P2MArgs<D>& a, std::string_view where);
template <int D>
void check_args(std::string_view stencil, const M2PArgs<D>& a, std::string_view where);
/// A particle p outside the domain, [lo, hi] on every axis (periodic or not, as the kernels
/// locate it): pmf::Error from `where` naming p, the axis, its coordinate and the domain.
template <int D>
[[noreturn]] void fail_outside(std::string_view where, const Grid<D>& g,
                               const std::type_identity_t<std::array<const real*, D>>& pos, std::size_t p);

} // namespace pmf::kernels
