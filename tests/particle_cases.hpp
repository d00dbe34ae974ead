// Particle sets for the kernel tests: the remeshed lattice after one step (at Eulerian CFL < ½ and
// at about 2), shuffled, clustered, and particles exactly on cell faces and on the periodic edge.
#pragma once
#include "engine/binning.hpp"
#include "engine/mesh.hpp"
#include "kernels/particle_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace pmf::test {

enum class Layout { lattice, shuffled, clustered, faces, advected };
inline const char* to_string(Layout l) {
    switch (l) {
    case Layout::lattice: return "lattice";
    case Layout::shuffled: return "shuffled";
    case Layout::clustered: return "clustered";
    case Layout::faces: return "faces";
    case Layout::advected: return "advected";
    }
    return "?";
}

template <int D>
struct ParticleCase {
    Grid<D> grid;
    std::array<std::vector<real>, D> x;
    std::vector<std::vector<real>> q;
    std::vector<TileRange> tiles;
    bool bin = true; ///< P2MArgs / M2PArgs::bin_unordered
    std::size_t count() const { return x[0].size(); }

    kernels::P2MArgs<D> p2m_args(const MeshView<D>& out, int ncomp, bool tiled = true) const {
        kernels::P2MArgs<D> a;
        a.grid = grid;
        for (int d = 0; d < D; ++d) a.pos[d] = x[d].data();
        a.count = count();
        a.ncomp = ncomp;
        for (int c = 0; c < ncomp; ++c) a.values[c] = q[c].data();
        a.out = out;
        if (tiled) a.tiles = tiles;
        a.bin_unordered = bin;
        return a;
    }
    kernels::M2PArgs<D> m2p_args(const MeshView<D>& in, int ncomp, std::vector<std::vector<real>>& out) const {
        kernels::M2PArgs<D> a;
        a.grid = grid;
        for (int d = 0; d < D; ++d) a.pos[d] = x[d].data();
        a.count = count();
        a.ncomp = ncomp;
        a.in = in;
        out.assign(ncomp, std::vector<real>(count()));
        for (int c = 0; c < ncomp; ++c) a.out[c] = out[c].data();
        a.bin_unordered = bin;
        return a;
    }
};

/// Clamps / wraps a coordinate into the domain of axis d.
template <int D>
real into_domain(const Grid<D>& g, int d, double x) {
    const double lo = g.lo[d], hi = g.hi(d);
    if (g.periodic[d]) {
        x = lo + std::fmod(std::fmod(x - lo, hi - lo) + (hi - lo), hi - lo);
        return real(x);
    }
    return real(std::clamp(x, lo, hi));
}

template <int D>
ParticleCase<D> make_case(Layout layout, const Grid<D>& g, int ncomp, unsigned seed) {
    ParticleCase<D> c;
    c.grid = g;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    std::size_t n = g.nodes();
    if (layout == Layout::lattice || layout == Layout::advected) {
        // One particle per node in mesh order, moved by a smooth displacement of < 0.45 cells, or
        // (advected) of up to 2 cells along x and y and 1 along the slow axis: the cells of 8
        // consecutive particles then depart from a lattice by 0 to 3 cells per axis, as in a VIC
        // step at Lagrangian CFL ¼ (Eulerian CFL ≈ 5).
        for (int d = 0; d < D; ++d) c.x[d].resize(n);
        std::size_t p = 0;
        for_each_node<D>(g.n, [&](const Index<D>& i) {
            for (int d = 0; d < D; ++d) {
                double s = 0;
                for (int e = 0; e < D; ++e) s += std::sin(0.37 * (e + 1) * i[e] + d);
                const double amp = layout == Layout::lattice ? 0.45 : d == D - 1 && D > 1 ? 1.0 : 2.0;
                c.x[d][p] = into_domain(g, d, g.x(d, i[d]) + amp * g.h[d] * s / D);
            }
            ++p;
        });
        c.tiles = lattice_tiles(g);
    } else {
        n = layout == Layout::faces ? n / 2 : 2 * n;
        for (int d = 0; d < D; ++d) c.x[d].resize(n);
        std::vector<std::array<double, D>> centre(3);
        for (auto& ce : centre)
            for (int d = 0; d < D; ++d) ce[d] = g.lo[d] + U(rng) * g.length(d);
        for (std::size_t p = 0; p < n; ++p)
            for (int d = 0; d < D; ++d) {
                double x = g.lo[d] + U(rng) * g.length(d);
                if (layout == Layout::clustered && p % 5 != 0) x = centre[p % 3][d] + (U(rng) - 0.5) * 3 * g.h[d];
                if (layout == Layout::faces) {
                    // exactly on a node / cell face, including lo and the upper end (periodic edge)
                    const int i = int(U(rng) * (g.cells(d) + 1));
                    x = g.lo[d] + i * g.h[d];
                    if (p % 7 == 0) x = g.hi(d);
                }
                c.x[d][p] = layout == Layout::faces && p % 7 == 0 ? real(g.hi(d)) : into_domain(g, d, x);
            }
        // Bin them (the tuned P2M takes tiles of a sorted set).
        std::array<const real*, D> px;
        for (int d = 0; d < D; ++d) px[d] = c.x[d].data();
        Binning<D> b;
        b.compute(g, px, n);
        for (int d = 0; d < D; ++d) {
            std::vector<real> y(n);
            for (std::size_t p = 0; p < n; ++p) y[p] = c.x[d][b.permutation()[p]];
            c.x[d].swap(y);
        }
        c.tiles.assign(b.tiles().begin(), b.tiles().end());
        if (layout == Layout::shuffled) {
            // A shuffled set has no tiles: the tuned kernels bin it (kernels::binning_pays) or,
            // with bin = false, take it in one serial range.
            std::vector<std::size_t> order(n);
            for (std::size_t p = 0; p < n; ++p) order[p] = p;
            std::shuffle(order.begin(), order.end(), rng);
            for (int d = 0; d < D; ++d) {
                std::vector<real> y(n);
                for (std::size_t p = 0; p < n; ++p) y[p] = c.x[d][order[p]];
                c.x[d].swap(y);
            }
            c.tiles.clear();
        }
    }
    c.q.assign(ncomp, std::vector<real>(c.count()));
    for (auto& v : c.q)
        for (auto& e : v) e = real(U(rng) - 0.3);
    return c;
}

/// The case's particles in random order, without tiles: particle p of the copy is particle
/// order[p] of c.
template <int D>
ParticleCase<D> shuffled_copy(const ParticleCase<D>& c, unsigned seed, std::vector<std::size_t>* order_out = nullptr) {
    std::vector<std::size_t> order(c.count());
    for (std::size_t p = 0; p < order.size(); ++p) order[p] = p;
    std::mt19937_64 rng(seed);
    std::shuffle(order.begin(), order.end(), rng);
    ParticleCase<D> s = c;
    for (std::size_t p = 0; p < c.count(); ++p) {
        for (int d = 0; d < D; ++d) s.x[d][p] = c.x[d][order[p]];
        for (std::size_t k = 0; k < c.q.size(); ++k) s.q[k][p] = c.q[k][order[p]];
    }
    s.tiles.clear();
    if (order_out) *order_out = std::move(order);
    return s;
}

} // namespace pmf::test
