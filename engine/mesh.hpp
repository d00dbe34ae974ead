// Uniform node-centred meshes and mesh fields with ghost layers.
//
// Grid<D>: nodes x_i = lo + i h along each axis. A periodic axis of N cells has N nodes (x_N ≡ x_0);
// a non-periodic axis of N cells has N + 1 nodes, the first and last on the walls. This vertex-centred
// convention is the one of the sine/cosine (DST-I/DCT-I) Poisson solvers and of mirror-image ghosts.
//
// MeshField<D>: `ncomp` components, each a contiguous block of the ghost-extended array, x fastest.
// MeshView<D> is its trivially copyable view; data points at node (0,…,0) of component 0, so node i of
// component c is data[c*comp_stride + Σ_d i_d stride_d] for -ghost ≤ i_d < n_d + ghost. Rows are
// padded so that node 0 of every x-row (and of every component) sits on a 64-byte boundary: the
// x-padding left of the ghosts and right of them (up to the next boundary) is allocated, zero after
// fill_zero, and never part of the field; the tuned kernels read and write whole aligned vectors.
#pragma once
#include "engine/aligned_buffer.hpp"
#include "engine/config.hpp"
#include "engine/error.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <type_traits>

namespace pmf {

template <int D>
using Index = std::array<int, D>;

/// lo + cells·h, evaluated in one (baseline-ISA) translation unit for every caller. Inline, the
/// per-ISA kernel units (built with -mfma and contraction) would fuse it into one FMA and get an
/// end 1 ulp away from the one drivers clamp particles to; a particle on the wall would then be
/// "outside" for the kernel.
double grid_axis_end(double lo, int cells, double h) noexcept;

template <int D>
struct Grid {
    static_assert(D >= 1 && D <= 3);
    std::array<int, D> n{};         ///< nodes per axis
    std::array<double, D> lo{};     ///< position of node 0
    std::array<double, D> h{};      ///< spacing
    std::array<bool, D> periodic{}; ///< periodic axes

    /// `cells` cells on [lo, hi] per axis (see the header comment for the node count).
    static Grid make(std::array<int, D> cells, std::array<double, D> lo, std::array<double, D> hi,
                     std::array<bool, D> periodic) {
        Grid g;
        for (int d = 0; d < D; ++d) {
            require(cells[d] >= 2, "Grid::make", "axis ", d, " needs at least 2 cells, got ", cells[d]);
            require(hi[d] > lo[d], "Grid::make", "axis ", d, " has hi = ", hi[d], " <= lo = ", lo[d]);
            g.n[d] = periodic[d] ? cells[d] : cells[d] + 1;
            g.lo[d] = lo[d];
            g.h[d] = (hi[d] - lo[d]) / cells[d];
            g.periodic[d] = periodic[d];
        }
        return g;
    }
    static Grid periodic_box(int cells, double lo, double hi) {
        std::array<int, D> c;
        std::array<double, D> l, u;
        std::array<bool, D> p;
        c.fill(cells), l.fill(lo), u.fill(hi), p.fill(true);
        return make(c, l, u, p);
    }

    int cells(int d) const noexcept { return periodic[d] ? n[d] : n[d] - 1; }
    double hi(int d) const noexcept { return grid_axis_end(lo[d], cells(d), h[d]); }
    double length(int d) const noexcept { return cells(d) * h[d]; }
    double x(int d, int i) const noexcept { return lo[d] + i * h[d]; }
    std::size_t nodes() const noexcept {
        std::size_t s = 1;
        for (int d = 0; d < D; ++d) s *= std::size_t(n[d]);
        return s;
    }
    double cell_volume() const noexcept {
        double v = 1;
        for (int d = 0; d < D; ++d) v *= h[d];
        return v;
    }
    bool operator==(const Grid&) const = default;
};

/// How a ghost layer relates to the interior (per axis and side).
/// periodic: copy of the opposite side; even: mirror image about the boundary node (symmetry,
/// homogeneous Neumann, tangential component at a slip wall); odd: negated mirror image (homogeneous
/// Dirichlet, normal component at a wall), the boundary node itself being zero.
enum class Ghost : std::uint8_t { periodic, even, odd };

std::string_view to_string(Ghost g) noexcept;

template <int D>
using GhostRules = std::array<std::array<Ghost, 2>, D>; ///< [axis][side: 0 = low, 1 = high]

/// Rules for a grid where every non-periodic side has the same rule `wall`.
template <int D>
GhostRules<D> ghost_rules(const Grid<D>& g, Ghost wall = Ghost::even) {
    GhostRules<D> r;
    for (int d = 0; d < D; ++d) r[d] = g.periodic[d] ? std::array{Ghost::periodic, Ghost::periodic} : std::array{wall, wall};
    return r;
}

template <int D>
struct MeshView {
    real* data = nullptr;                 ///< node (0,…,0) of component 0
    std::array<int, D> n{};               ///< interior nodes per axis
    int ghost = 0;                        ///< ghost layers on every side
    std::array<std::ptrdiff_t, D> stride{}; ///< stride[0] = 1
    std::ptrdiff_t comp_stride = 0;
    int ncomp = 0;

    std::ptrdiff_t offset(const Index<D>& i) const noexcept {
        std::ptrdiff_t o = 0;
        for (int d = 0; d < D; ++d) o += std::ptrdiff_t(i[d]) * stride[d];
        return o;
    }
    real* comp(int c) const noexcept { return data + c * comp_stride; }
    real& at(int c, const Index<D>& i) const noexcept { return data[c * comp_stride + offset(i)]; }
    std::size_t interior_nodes() const noexcept {
        std::size_t s = 1;
        for (int d = 0; d < D; ++d) s *= std::size_t(n[d]);
        return s;
    }
};

template <int D>
class MeshField {
  public:
    MeshField() = default;
    MeshField(const Grid<D>& grid, int ncomp, int ghost) { reset(grid, ncomp, ghost); }

    void reset(const Grid<D>& grid, int ncomp, int ghost) {
        require(ncomp >= 1, "MeshField", "ncomp must be >= 1, got ", ncomp);
        require(ghost >= 0, "MeshField", "ghost must be >= 0, got ", ghost);
        m_grid = grid;
        m_ncomp = ncomp;
        m_ghost = ghost;
        constexpr std::ptrdiff_t a = std::ptrdiff_t(alignment / sizeof(real)); // values per 64 bytes
        const std::ptrdiff_t left = (ghost + a - 1) / a * a;                   // padding + ghosts
        // Rows and planes are an odd number of 64-byte lines apart. A power-of-two stride (rows of
        // 128 nodes, planes of 128²) maps a column of nodes to a few cache sets: a y or z sweep
        // (the split remesh panels) then misses L1 and L2 on every node, at +13 % of the time of
        // remesh_split/3d (planes of 128·126 vs 128·128 rows, same per-node work).
        const auto odd_lines = [](std::ptrdiff_t v) { return (v / a) % 2 == 0 ? v + a : v; };
        std::ptrdiff_t s = 1;
        for (int d = 0; d < D; ++d) {
            m_stride[d] = s;
            s *= d == 0 ? (left + grid.n[0] + ghost + a - 1) / a * a : grid.n[d] + 2 * ghost;
            if (d + 1 < D) s = odd_lines(s);
        }
        // Each component is followed by at least 32 values of padding, so a full-width SIMD access
        // that runs past the last ghost row of a component (the lattice kernels go up to W + 2
        // values beyond a row's footprint) never touches the next component.
        m_comp_stride = (s + 32 + a - 1) / a * a;
        m_buf.reset(std::size_t(m_comp_stride) * ncomp);
        m_origin = left;
        for (int d = 1; d < D; ++d) m_origin += ghost * m_stride[d];
    }

    const Grid<D>& grid() const noexcept { return m_grid; }
    int ncomp() const noexcept { return m_ncomp; }
    int ghost() const noexcept { return m_ghost; }

    MeshView<D> view() noexcept {
        MeshView<D> v;
        v.data = m_buf.data() + m_origin;
        v.n = m_grid.n;
        v.ghost = m_ghost;
        v.stride = m_stride;
        v.comp_stride = m_comp_stride;
        v.ncomp = m_ncomp;
        return v;
    }
    real& at(int c, const Index<D>& i) noexcept { return view().at(c, i); }
    real at(int c, const Index<D>& i) const noexcept { return const_cast<MeshField*>(this)->view().at(c, i); }

    /// Zeroes interior and ghosts of every component.
    void fill_zero() noexcept { m_buf.fill_zero(); }
    /// Raw extended storage of component c (including ghosts and padding).
    real* storage(int c) noexcept { return m_buf.data() + c * m_comp_stride; }
    std::size_t storage_size() const noexcept { return std::size_t(m_comp_stride); }

  private:
    Grid<D> m_grid{};
    int m_ncomp = 0, m_ghost = 0;
    std::array<std::ptrdiff_t, D> m_stride{};
    std::ptrdiff_t m_comp_stride = 0, m_origin = 0;
    AlignedBuffer<real> m_buf;
};

/// Checks that rules and the view agree (periodic on both sides or neither; enough interior nodes
/// for mirror images). Throws pmf::Error naming `where`.
template <int D>
void check_ghost_rules(const MeshView<D>& v, const std::type_identity_t<GhostRules<D>>& rules, std::string_view where);

/// Fills the ghost layers of component c from the interior, axis by axis (corners included).
template <int D>
void fill_ghosts(const MeshView<D>& v, int c, const std::type_identity_t<GhostRules<D>>& rules);

/// Folds what was deposited into the ghost layers of component c back onto the interior nodes they
/// image (periodic copy or mirror with sign), then zeroes the ghosts. The adjoint of fill_ghosts;
/// P2M calls it so that mass deposited across a boundary is not lost. With `layers` ≥ 0 only the
/// innermost min(layers, ghost) layers are folded: the caller guarantees that the others are zero
/// (a zeroed mesh that received a P2M reaching `layers` ghosts, mesh_ghost_layers), and the fold
/// then walks the ghost volume the deposit can touch instead of all of it.
template <int D>
void sum_ghosts(const MeshView<D>& v, int c, const std::type_identity_t<GhostRules<D>>& rules, int layers = -1);

/// Applies a function to every interior node index in x-fastest order (serial, for setup and tests).
template <int D, class F>
void for_each_node(const std::type_identity_t<std::array<int, D>>& n, F&& f) {
    Index<D> i{};
    if constexpr (D == 1) {
        for (i[0] = 0; i[0] < n[0]; ++i[0]) f(i);
    } else if constexpr (D == 2) {
        for (i[1] = 0; i[1] < n[1]; ++i[1])
            for (i[0] = 0; i[0] < n[0]; ++i[0]) f(i);
    } else {
        for (i[2] = 0; i[2] < n[2]; ++i[2])
            for (i[1] = 0; i[1] < n[1]; ++i[1])
                for (i[0] = 0; i[0] < n[0]; ++i[0]) f(i);
    }
}

} // namespace pmf
