#include "drivers/gas/gas_metrics.hpp"

#include "kernels/operators.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pmf::drivers::gas {

namespace {

/// Least-squares line x = a + b y through (y_k, x_k).
bool fit(const std::vector<double>& y, const std::vector<double>& x, double& a, double& b) {
    const std::size_t n = y.size();
    if (n < 2) return false;
    double sy = 0, sx = 0, syy = 0, sxy = 0;
    for (std::size_t k = 0; k < n; ++k) sy += y[k], sx += x[k], syy += y[k] * y[k], sxy += x[k] * y[k];
    const double det = n * syy - sy * sy;
    if (!(std::abs(det) > 0)) return false;
    b = (n * sxy - sy * sx) / det;
    a = (sx - b * sy) / n;
    return true;
}

} // namespace

WallInteraction shock_boundary_layer_metrics(const Grid<2>& g, const MeshView<2>& w, const WallMetricsOptions& opt) {
    const int nx = g.n[0], ny = g.n[1];
    const double hx = g.h[0], hy = g.h[1], H = g.length(1), L = g.length(0);
    const double jump = opt.jump;
    // the first row above the wall band
    const int jband = std::clamp(int(std::ceil(opt.wall_band * L / hy)), 1, ny - 1);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    WallInteraction r;
    r.vortex_centre = r.triple_point = {nan, nan};
    r.vortex_height = r.reflected_shock_x = nan;
    auto p = [&](int i, int j) { return double(w.at(2, {i, j})); };

    // leading shock front of every row
    std::vector<double> front(ny, nan);
    for (int j = 0; j < ny; ++j) {
        double prev = 0;
        for (int i = std::max(1, nx / 4); i < nx - 1; ++i) {
            const double s = (p(i + 1, j) - p(i - 1, j)) / (p(i + 1, j) + p(i - 1, j));
            if (s > jump) {
                const double f = i > nx / 4 && s > prev ? (jump - prev) / (s - prev) : 1.0;
                front[j] = g.x(0, i - 1) + f * hx;
                break;
            }
            prev = s;
        }
    }
    // the upper half: median position and the line x = a1 + b1 y
    std::vector<double> yu, xu;
    for (int j = ny / 2; j < ny; ++j)
        if (std::isfinite(front[j])) yu.push_back(g.x(1, j)), xu.push_back(front[j]);
    if (xu.size() < 2) return r;
    std::vector<double> sorted = xu;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double xs = sorted[sorted.size() / 2];
    r.reflected_shock_x = xs;
    double a1 = xs, b1 = 0;
    fit(yu, xu, a1, b1);

    // the lambda's forward leg and the triple point
    std::vector<double> yl, xl;
    for (int j = jband; j < ny / 2; ++j)
        if (std::isfinite(front[j]) && a1 + b1 * g.x(1, j) - front[j] > opt.leg_offset * L)
            yl.push_back(g.x(1, j)), xl.push_back(front[j]);
    double a2, b2;
    if (yl.size() >= 4 && fit(yl, xl, a2, b2) && std::abs(b1 - b2) > 1e-12) {
        const double y = (a2 - a1) / (b1 - b2);
        r.triple_point = {a1 + b1 * y, y};
    }

    // vorticity and the primary vortex
    MeshField<2> om(g, 1, 0);
    kernels::curl<2>(g, w, 0, om.view(), 0, 2);
    auto o = om.view();
    const int i0 = std::clamp(int(std::ceil((xs - g.lo[0]) / hx)), 1, nx - 1);
    const int i1 = std::clamp(int(std::floor(0.95 * L / hx)), i0, nx - 1);
    const int j0 = jband, j1 = std::clamp(int(std::floor(0.5 * H / hy)), j0, ny - 1);
    int ic = -1, jc = -1;
    double wmin = 0;
    for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
            if (o.at(0, {i, j}) < wmin) wmin = o.at(0, {i, j}), ic = i, jc = j;
    if (ic < 0) return r;
    r.vortex_centre = {g.x(0, ic), g.x(1, jc)};
    const int wx = i1 - i0 + 1;
    std::vector<char> seen(std::size_t(wx) * (j1 + 1), 0);
    std::vector<std::pair<int, int>> stack{{ic, jc}};
    seen[std::size_t(jc) * wx + (ic - i0)] = 1;
    int itop = ic, jtop = jc;
    while (!stack.empty()) {
        const auto [i, j] = stack.back();
        stack.pop_back();
        if (j > jtop) jtop = j, itop = i;
        const int nb[4][2] = {{i + 1, j}, {i - 1, j}, {i, j + 1}, {i, j - 1}};
        for (const auto& q : nb) {
            if (q[0] < i0 || q[0] > i1 || q[1] < j0 || q[1] > j1) continue;
            char& s = seen[std::size_t(q[1]) * wx + (q[0] - i0)];
            if (s || !(o.at(0, {q[0], q[1]}) < 0)) continue;
            s = 1;
            stack.push_back({q[0], q[1]});
        }
    }
    double y = g.x(1, jtop);
    if (jtop + 1 < ny) {
        const double a = o.at(0, {itop, jtop}), b = o.at(0, {itop, jtop + 1});
        if (a < 0 && b >= 0) y += hy * a / (a - b);
    }
    r.vortex_height = y - g.lo[1];
    return r;
}

} // namespace pmf::drivers::gas
