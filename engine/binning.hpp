// Deterministic, stable, parallel counting sort of particles by cell (DESIGN.md §2.3).
//
// compute(): a stable counting sort by bucket (2^14 consecutive cells: per-thread counts over
// contiguous particle chunks, a scan in (bucket, thread) order, an in-order scatter), then, bucket
// by bucket on the threads, a stable counting sort by cell. The resulting permutation is the unique
// stable sort by cell index (x fastest), so it does not depend on the thread count. No atomics; buffers persist between calls.
// Cells are floor((x - lo)/h) per axis; a particle outside a non-periodic axis [lo, hi], or outside
// [lo, lo + L] on a periodic axis, is an error that names it. The sorted order groups particles by
// slab, and tiles() gives one TileRange per non-empty slab for the tiled kernels.
#pragma once
#include "engine/mesh.hpp"
#include "engine/tiling.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace pmf {

/// The cell (or node) along one axis of s = (x − lo)/h (+ ½ by nearest node) on n of them:
/// floor(s) by truncation for 0 ≤ s < n, `past_end` for s ≥ n, and 0 for s < 0 and NaN (no cast
/// of them).
inline int axis_cell(double s, int n, int past_end) { return s >= 0 ? (s < n ? int(s) : past_end) : 0; }

/// What the key pass of Binning::compute needs per axis. Particle i's key is
/// Σ_d axis_cell((x_d − origin[d]) · inv_h[d], n[d], past_end[d]) · mult[d] (origin = lo, or
/// lo − ½h by nearest node), the cell or nearest node's index with x fastest; a particle outside
/// [lo[d], hi_ok[d]] on some axis, or NaN there, gets key 0 and is reported.
template <int D>
struct BinKeyParams {
    std::array<double, D> origin{}, inv_h{}, lo{}, hi_ok{};
    std::array<int, D> n{}, past_end{};
    std::array<std::uint32_t, D> mult{};
};

/// A key pass: key[i] for particles i ∈ [b, e); returns the first particle outside the domain, or
/// SIZE_MAX. bin_keys below is the plain form; the tuned kernels have a SIMD one
/// (kernels::tuned_bin_keys) that gives the same keys.
template <int D>
using BinKeyPass = std::size_t (*)(const BinKeyParams<D>& k, const std::array<const real*, D>& pos, std::size_t b,
                                   std::size_t e, std::uint32_t* key);

template <int D>
std::size_t bin_keys(const BinKeyParams<D>& k, const std::array<const real*, D>& pos, std::size_t b, std::size_t e,
                     std::uint32_t* key);

template <int D>
class Binning {
  public:
    /// What a particle is sorted by: its cell, floor((x − lo)/h) per axis, or its nearest node,
    /// floor((x − lo)/h + ½) (node n of a periodic axis is node 0). The nearest node gives a
    /// lattice moved by less than half a cell its mesh order back; cells do not (two particles of
    /// neighbouring nodes share a cell where they moved apart by less than a cell).
    enum class Key { cell, nearest_node };

    /// Sorts `count` particles with positions pos[d][i] on `grid`; a particle outside the domain
    /// is a pmf::Error from `where`. `keys` computes the keys (bin_keys if null); any pass gives
    /// the same permutation.
    void compute(const Grid<D>& grid, const std::array<const real*, D>& pos, std::size_t count,
                 std::string_view where = "Binning::compute", Key by = Key::cell, BinKeyPass<D> keys = nullptr);

    /// The key pass's parameters for `grid` (those compute() uses).
    static BinKeyParams<D> key_params(const Grid<D>& grid, Key by);

    /// New particle i is old particle permutation()[i]. Formed on the first call after compute(),
    /// from the two maps of the buckets' order: the sort itself does not write it (one random
    /// write a particle less in its pass by cell), since the binned kernels need it only to name a
    /// particle outside the domain (original_index).
    std::span<const std::uint32_t> permutation();
    /// permutation()[k] without forming the permutation.
    std::uint32_t original_index(std::size_t k) const noexcept { return m_bucket_index[m_from_bucket[k]]; }
    /// Tiles of the sorted order (one per non-empty slab, increasing).
    std::span<const TileRange> tiles() const noexcept { return m_tiles; }
    /// cell_start()[c] .. cell_start()[c+1]: the sorted particles in cell (or nearest node) c
    /// (size cells + 1).
    std::span<const std::uint32_t> cell_start() const noexcept { return m_cell_start; }

    /// to[k] = from[permutation()[k]] (a column into sorted order), or with `back` from[k] into
    /// to[permutation()[k]] (sorted order back into the particles'), through `via` (count reals):
    /// first into the buckets' order (the particles read in order, one stream of writes per
    /// bucket), then inside each bucket's range. Straight through the permutation, each element
    /// is a random access to the whole column (p2m/3d/mp4/simd/shuffled, 4 columns: 24.7–24.8 ns
    /// that way, 22.7–22.8 this way; README, "Shuffled sets", has the A/B).
    void permute_column(const real* from, real* to, real* via, bool back = false) const;

    /// Sorts and permutes a particle set in place; returns the tiles of the new order.
    template <class Set>
    std::span<const TileRange> sort(const Grid<D>& grid, Set& set, BinKeyPass<D> keys = nullptr) {
        std::array<const real*, D> p;
        for (int d = 0; d < D; ++d) p[d] = set.pos(d);
        compute(grid, p, set.size(), "Binning::sort", Key::cell, keys);
        set.permute(permutation());
        return m_tiles;
    }

  private:
    static constexpr std::size_t bucket_cells = std::size_t(1) << 14; ///< cells a bucket (64 KiB of counts)
    std::vector<std::uint32_t> m_key, m_perm, m_counts, m_cell_start, m_bucket_start, m_bucket_key, m_bucket_index;
    std::vector<std::uint32_t> m_local;       ///< per thread: a bucket's counts per cell
    std::vector<std::uint32_t> m_bucket_pos;  ///< particle i's place in the buckets' order
    std::vector<std::uint32_t> m_from_bucket; ///< sorted particle k's place in the buckets' order
    std::vector<TileRange> m_tiles;
    bool m_perm_formed = false; ///< m_perm is that of the last compute()
};

extern template class Binning<1>;
extern template class Binning<2>;
extern template class Binning<3>;

} // namespace pmf
