#include "engine/mesh.hpp"

#include <omp.h>

#include <algorithm>

namespace pmf {

double grid_axis_end(double lo, int cells, double h) noexcept { return lo + cells * h; }

std::string_view to_string(Ghost g) noexcept {
    switch (g) {
    case Ghost::periodic: return "periodic";
    case Ghost::even: return "even";
    case Ghost::odd: return "odd";
    }
    return "?";
}

namespace {

/// Calls f(line) for every line along `axis`, with line pointing at axis-index 0; the other axes run
/// over the interior (axes in `interior`) or the range extended by `ghost` layers.
template <int D, class F>
void for_each_line(const MeshView<D>& v, int c, int axis, const std::type_identity_t<std::array<bool, D>>& interior,
                   int ghost, F&& f) {
    std::array<int, D> lo{}, hi{};
    for (int d = 0; d < D; ++d) {
        const int g = interior[d] ? 0 : ghost;
        lo[d] = -g;
        hi[d] = v.n[d] + g;
    }
    lo[axis] = 0;
    hi[axis] = 1;
    // The lines in x-fastest order, split into one contiguous range per thread; each thread decodes
    // its first line and steps from there (no list of line starts allocated per call).
    std::ptrdiff_t count = 1;
    for (int d = 0; d < D; ++d) count *= hi[d] - lo[d];
    real* base = v.comp(c);
#pragma omp parallel if (count > 64)
    {
        const std::ptrdiff_t nt = omp_get_num_threads(), t = omp_get_thread_num();
        const std::ptrdiff_t l0 = count * t / nt, l1 = count * (t + 1) / nt;
        Index<D> i;
        std::ptrdiff_t rest = l0;
        for (int d = 0; d < D; ++d) {
            const std::ptrdiff_t e = hi[d] - lo[d];
            i[d] = lo[d] + int(rest % e);
            rest /= e;
        }
        for (std::ptrdiff_t l = l0; l < l1; ++l) {
            f(base + v.offset(i));
            for (int d = 0; d < D; ++d) {
                if (++i[d] < hi[d]) break;
                i[d] = lo[d];
            }
        }
    }
}

} // namespace

template <int D>
void check_ghost_rules(const MeshView<D>& v, const std::type_identity_t<GhostRules<D>>& rules, std::string_view where) {
    for (int d = 0; d < D; ++d) {
        const bool p0 = rules[d][0] == Ghost::periodic, p1 = rules[d][1] == Ghost::periodic;
        require(p0 == p1, where, "axis ", d, ": periodic on one side only (", to_string(rules[d][0]), ", ",
                to_string(rules[d][1]), ")");
        require(p0 || v.n[d] > v.ghost, where, "axis ", d, ": ", v.n[d], " nodes cannot mirror ", v.ghost,
                " ghost layers");
        require(!p0 || v.n[d] >= v.ghost, where, "axis ", d, ": ", v.n[d], " periodic nodes cannot fill ",
                v.ghost, " ghost layers");
    }
}

template <int D>
void fill_ghosts(const MeshView<D>& v, int c, const std::type_identity_t<GhostRules<D>>& rules) {
    check_ghost_rules(v, rules, "fill_ghosts");
    const int g = v.ghost;
    if (g == 0) return;
    for (int a = 0; a < D; ++a) {
        std::array<bool, D> interior{};
        for (int d = 0; d < D; ++d) interior[d] = d > a;
        const std::ptrdiff_t s = v.stride[a];
        const int n = v.n[a];
        const auto r = rules[a];
        for_each_line(v, c, a, interior, g, [&](real* line) {
            for (int k = 1; k <= g; ++k) {
                switch (r[0]) {
                case Ghost::periodic: line[-k * s] = line[(n - k) * s]; break;
                case Ghost::even: line[-k * s] = line[k * s]; break;
                case Ghost::odd: line[-k * s] = -line[k * s]; break;
                }
                switch (r[1]) {
                case Ghost::periodic: line[(n - 1 + k) * s] = line[(k - 1) * s]; break;
                case Ghost::even: line[(n - 1 + k) * s] = line[(n - 1 - k) * s]; break;
                case Ghost::odd: line[(n - 1 + k) * s] = -line[(n - 1 - k) * s]; break;
                }
            }
        });
    }
}

template <int D>
void sum_ghosts(const MeshView<D>& v, int c, const std::type_identity_t<GhostRules<D>>& rules, int layers) {
    check_ghost_rules(v, rules, "sum_ghosts");
    const int g = layers < 0 ? v.ghost : std::min(layers, v.ghost);
    if (g == 0) return;
    for (int a = 0; a < D; ++a) {
        std::array<bool, D> interior{};
        for (int d = 0; d < D; ++d) interior[d] = d < a;
        const std::ptrdiff_t s = v.stride[a];
        const int n = v.n[a];
        const auto r = rules[a];
        for_each_line(v, c, a, interior, g, [&](real* line) {
            for (int k = 1; k <= g; ++k) {
                real& lo = line[-k * s];
                real& hi = line[(n - 1 + k) * s];
                switch (r[0]) {
                case Ghost::periodic: line[(n - k) * s] += lo; break;
                case Ghost::even: line[k * s] += lo; break;
                case Ghost::odd: line[k * s] -= lo; break;
                }
                switch (r[1]) {
                case Ghost::periodic: line[(k - 1) * s] += hi; break;
                case Ghost::even: line[(n - 1 - k) * s] += hi; break;
                case Ghost::odd: line[(n - 1 - k) * s] -= hi; break;
                }
                lo = 0;
                hi = 0;
            }
            if (r[0] == Ghost::odd) line[0] = 0;
            if (r[1] == Ghost::odd) line[(n - 1) * s] = 0;
        });
    }
}

#define PMF_INSTANTIATE(D)                                                                                   \
    template void check_ghost_rules<D>(const MeshView<D>&, const GhostRules<D>&, std::string_view);        \
    template void fill_ghosts<D>(const MeshView<D>&, int, const GhostRules<D>&);                           \
    template void sum_ghosts<D>(const MeshView<D>&, int, const GhostRules<D>&, int);
PMF_INSTANTIATE(1)
PMF_INSTANTIATE(2)
PMF_INSTANTIATE(3)
#undef PMF_INSTANTIATE

} // namespace pmf
