#include "kernels/poisson.hpp"

#include "engine/error.hpp"
#include "kernels/operators.hpp"

#include <cmath>
#include <memory>
#include <numbers>

namespace pmf::kernels {

using std::numbers::pi;

PoissonBoundary parse_poisson_boundary(std::string_view s) {
    for (PoissonBoundary b : {PoissonBoundary::periodic, PoissonBoundary::dirichlet, PoissonBoundary::neumann,
                              PoissonBoundary::unbounded})
        if (s == to_string(b)) return b;
    fail("parse_poisson_boundary", "unknown boundary '", s, "'; allowed: periodic, dirichlet, neumann, unbounded");
}
std::string_view to_string(PoissonBoundary b) {
    switch (b) {
    case PoissonBoundary::periodic: return "periodic";
    case PoissonBoundary::dirichlet: return "dirichlet";
    case PoissonBoundary::neumann: return "neumann";
    case PoissonBoundary::unbounded: return "unbounded";
    }
    return "?";
}
SpectralFilter parse_spectral_filter(std::string_view s) {
    if (s == "none") return SpectralFilter::none;
    if (s == "hou_li") return SpectralFilter::hou_li;
    fail("parse_spectral_filter", "unknown spectral filter '", s, "'; allowed: none, hou_li");
}

Symbol parse_symbol(std::string_view s) {
    if (s == "spectral") return Symbol::spectral;
    if (s == "fd2") return Symbol::fd2;
    if (s == "fd4") return Symbol::fd4;
    fail("parse_symbol", "unknown Laplacian symbol '", s, "'; allowed: spectral, fd2, fd4");
}

int fft_friendly_size(int n) {
    for (int m = std::max(n, 1);; ++m) {
        int r = m;
        for (int p : {2, 3, 5, 7})
            while (r % p == 0) r /= p;
        if (r == 1) return m;
    }
}

// ------------------------------------------------------------------------------------ kernels

namespace {
double binomial(int n, int k) {
    double b = 1;
    for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
    return b;
}
/// Laguerre polynomial L_n(t).
double laguerre(int n, double t) {
    double s = 0, term = 1; // term = t^k / k!
    for (int k = 0; k <= n; ++k) {
        s += (k % 2 ? -1.0 : 1.0) * binomial(n, k) * term;
        term *= t / (k + 1);
    }
    return s;
}
/// E1(t) + ln t, accurate for small t (series) and large t.
double e1_plus_log(double t) {
    constexpr double euler_gamma = 0.57721566490153286;
    if (t < 1.0) {
        double s = 0, term = 1;
        for (int k = 1; k < 40; ++k) {
            term *= -t / k; // (−t)^k / k!
            s += term / k;
            if (std::abs(term) < 1e-18) break;
        }
        return -euler_gamma - s;
    }
    return -std::expint(-t) + std::log(t);
}
} // namespace

double q_2d(double r, double sigma, int order, double kc) {
    if (order == 0) return 1 - std::cyl_bessel_j(0.0, kc * r);
    const int m = order / 2;
    const double t = r * r / (2 * sigma * sigma);
    return 1 - std::exp(-t) * laguerre(m - 1, t);
}

double green_2d(double r, double sigma, int order) {
    const int m = order / 2;
    const double t = r * r / (2 * sigma * sigma);
    // ln r + ½E1(t) = ½ ln(2σ²) + ½(E1(t) + ln t)
    double g = 0.5 * std::log(2 * sigma * sigma) + 0.5 * e1_plus_log(t);
    double poly = 0;
    for (int k = 1; k <= m - 1; ++k) {
        double sum = 0, term = 1;
        for (int j = 0; j < k; ++j) {
            sum += term;
            term *= t / (j + 1);
        }
        poly += (k % 2 ? -1.0 : 1.0) * binomial(m - 1, k) / k * std::exp(-t) * sum;
    }
    g += 0.5 * poly;
    return -g / (2 * pi);
}

double green_3d(double r, double sigma, int order) {
    const double rho = r / sigma, st = rho / std::sqrt(2.0); // √t
    if (r == 0) {
        const double base = std::sqrt(2 / pi) / (4 * pi * sigma); // lim erf(√t)/(4πr)
        return order == 4 ? base * 1.5 : base;                       // + √t e^{−t}/(√π 4πr) → ½ base
    }
    double v = std::erf(st);
    if (order == 4) v += st * std::exp(-st * st) / std::sqrt(pi);
    return v / (4 * pi * r);
}

double q_3d(double r, double sigma, int order) {
    const double st = r / (sigma * std::sqrt(2.0)), t = st * st;
    double poly = order == 4 ? 1 - t : 1;
    return std::erf(st) - 2 / std::sqrt(pi) * st * std::exp(-t) * poly;
}

// ------------------------------------------------------------------------------------ helpers

namespace {

/// Copies a box of a mesh component into a contiguous x-fastest buffer of extents `bn` (offsets
/// `from` in the mesh, `count` values per axis, written at the buffer origin) and back.
template <int D>
void gather_box(const MeshView<D>& v, int c, const Index<D>& from, const Index<D>& count, double* buf,
                const std::array<int, D>& bn) {
    for_each_row<D>(count, [&](const Index<D>& r) {
        Index<D> src = r;
        std::ptrdiff_t dst = 0, s = 1;
        for (int d = 0; d < D; ++d) {
            src[d] += from[d];
            dst += r[d] * s;
            s *= bn[d];
        }
        const real* p = v.comp(c) + v.offset(src);
        double* q = buf + dst;
        for (int i = 0; i < count[0]; ++i) q[i] = double(p[i]);
    });
}
template <int D>
void scatter_box(const double* buf, const std::array<int, D>& bn, double scale, const MeshView<D>& v, int c,
                 const Index<D>& from, const Index<D>& count) {
    for_each_row<D>(count, [&](const Index<D>& r) {
        Index<D> dst = r;
        std::ptrdiff_t src = 0, s = 1;
        for (int d = 0; d < D; ++d) {
            dst[d] += from[d];
            src += r[d] * s;
            s *= bn[d];
        }
        real* p = v.comp(c) + v.offset(dst);
        const double* q = buf + src;
        for (int i = 0; i < count[0]; ++i) p[i] = real(scale * q[i]);
    });
}

double symbol_1d(double k, double h, Symbol s) {
    if (s == Symbol::spectral) return k * k;
    const double sn = std::sin(0.5 * k * h), s2 = sn * sn;
    const double c = 4 / (h * h);
    return s == Symbol::fd2 ? c * s2 : c * (s2 + s2 * s2 / 3);
}

template <int D>
std::size_t prod(const std::array<int, D>& n) {
    std::size_t p = 1;
    for (int v : n) p *= std::size_t(v);
    return p;
}

/// Complex spectrum of an r2c transform: extents (n0/2+1, n1, n2); index → signed wavenumbers.
template <int D>
struct Spectrum {
    std::array<int, D> n{}, c{}; // real extents, complex extents
    std::array<double, D> dk{};  // 2π/L per axis
    explicit Spectrum(const std::array<int, D>& real_n, const std::array<double, D>& length) : n(real_n), c(real_n) {
        c[0] = n[0] / 2 + 1;
        for (int d = 0; d < D; ++d) dk[d] = 2 * pi / length[d];
    }
    /// signed mode number along axis d of index m; nyquist set when m is the Nyquist index
    int mode(int d, int m, bool& nyquist) const {
        nyquist = n[d] % 2 == 0 && m == n[d] / 2;
        if (d == 0) return m;
        return m <= n[d] / 2 ? m : m - n[d];
    }
};

/// Calls f(linear complex index, k vector, |k|², any-Nyquist flag) over a spectrum, in parallel.
template <int D, class F>
void for_each_mode(const Spectrum<D>& s, F&& f) {
    for_each_row<D>(s.c, [&](const Index<D>& r) {
        std::size_t base = 0, st = 1;
        std::array<double, D> k{};
        bool nyq = false;
        double k2_rest = 0;
        for (int d = 0; d < D; ++d) {
            base += std::size_t(r[d]) * st;
            st *= std::size_t(s.c[d]);
        }
        for (int d = 1; d < D; ++d) {
            bool ny;
            k[d] = s.mode(d, r[d], ny) * s.dk[d];
            nyq = nyq || ny;
            k2_rest += k[d] * k[d];
        }
        for (int m = 0; m < s.c[0]; ++m) {
            bool ny0;
            k[0] = s.mode(0, m, ny0) * s.dk[0];
            f(base + m, k, k2_rest + k[0] * k[0], nyq || ny0);
        }
    });
}

void check_grid_bc(const auto& g, const auto& bc, const char* where) {
    const int D = int(bc.size());
    bool any_unbounded = false, all_unbounded = true;
    for (int d = 0; d < D; ++d) {
        const bool p = bc[d] == PoissonBoundary::periodic;
        require(p == g.periodic[d], where, "axis ", d, ": boundary '", to_string(bc[d]), "' on a ",
                g.periodic[d] ? "periodic" : "non-periodic", " grid axis");
        any_unbounded = any_unbounded || bc[d] == PoissonBoundary::unbounded;
        all_unbounded = all_unbounded && bc[d] == PoissonBoundary::unbounded;
    }
    require(!any_unbounded || all_unbounded, where, "an unbounded solve needs every axis unbounded");
}

/// Samples a kernel on the padded grid at signed offsets (index i ↔ i or i − N).
template <int D, class F>
void sample_kernel(const std::array<int, D>& tn, const Grid<D>& g, double* buf, F&& k) {
    for_each_row<D>(tn, [&](const Index<D>& r) {
        std::array<double, D> x;
        std::size_t base = 0, st = 1;
        for (int d = 0; d < D; ++d) {
            base += std::size_t(r[d]) * st;
            st *= std::size_t(tn[d]);
            if (d > 0) x[d] = (r[d] <= tn[d] / 2 ? r[d] : r[d] - tn[d]) * g.h[d];
        }
        for (int m = 0; m < tn[0]; ++m) {
            x[0] = (m <= tn[0] / 2 ? m : m - tn[0]) * g.h[0];
            buf[base + m] = k(x);
        }
    });
}

} // namespace

// ------------------------------------------------------------------------------------ Poisson

template <int D>
struct PoissonSolver<D>::Impl {
    Grid<D> grid;
    std::array<PoissonBoundary, D> bc;
    PoissonOptions opt;
    enum class Mode { periodic, r2r, unbounded } mode;
    std::array<int, D> tn{};      // transform extents
    Index<D> from{};              // first mesh node of the transform box
    FftPlan fwd, bwd;
    AlignedBuffer<double> rbuf;   // real data
    AlignedBuffer<Complex> cbuf;  // spectrum (periodic / unbounded)
    AlignedBuffer<double> inv_symbol; // periodic & r2r: 1/λ per mode (0 for the zero mode) × normalisation
    AlignedBuffer<Complex> green;     // unbounded: Ĝ × h^D / N

    void setup() {
        check_grid_bc(grid, bc, "PoissonSolver");
        mode = bc[0] == PoissonBoundary::unbounded ? Mode::unbounded : Mode::periodic;
        for (int d = 0; d < D; ++d)
            if (bc[d] == PoissonBoundary::dirichlet || bc[d] == PoissonBoundary::neumann) mode = Mode::r2r;
        const std::span<const int> dims(tn.data(), D);
        if (mode == Mode::periodic) {
            tn = grid.n;
            setup_periodic(dims);
        } else if (mode == Mode::r2r) {
            setup_r2r();
        } else {
            setup_unbounded(dims);
        }
    }

    void setup_periodic(std::span<const int> dims) {
        fwd = FftPlan::r2c(dims, opt.rigour);
        bwd = FftPlan::c2r(dims, opt.rigour);
        rbuf.reset(fwd.real_size());
        cbuf.reset(fwd.complex_size());
        std::array<double, D> L;
        for (int d = 0; d < D; ++d) L[d] = grid.length(d);
        Spectrum<D> s(tn, L);
        inv_symbol.reset(fwd.complex_size());
        const double norm = 1.0 / double(prod<D>(tn));
        for_each_mode(s, [&](std::size_t i, const std::array<double, D>& k, double, bool) {
            double lam = 0;
            for (int d = 0; d < D; ++d) lam += symbol_1d(k[d], grid.h[d], opt.symbol);
            inv_symbol[i] = lam > 0 ? norm / lam : 0.0;
        });
    }

    void setup_r2r() {
        std::array<R2RKind, D> kf, kb;
        std::array<std::vector<double>, D> lam1;
        double norm = 1;
        for (int d = 0; d < D; ++d) {
            const int n = grid.n[d];
            const double h = grid.h[d];
            switch (bc[d]) {
            case PoissonBoundary::periodic:
                tn[d] = n, from[d] = 0, kf[d] = R2RKind::r2hc, kb[d] = R2RKind::hc2r, norm *= n;
                lam1[d].resize(n);
                for (int m = 0; m < n; ++m) lam1[d][m] = symbol_1d(2 * pi * (m <= n / 2 ? m : n - m) / (n * h), h, opt.symbol);
                break;
            case PoissonBoundary::dirichlet:
                require(n >= 3, "PoissonSolver", "axis ", d, " has too few nodes for Dirichlet walls: ", n);
                tn[d] = n - 2, from[d] = 1, kf[d] = kb[d] = R2RKind::dst1, norm *= 2.0 * (n - 1);
                lam1[d].resize(n - 2);
                for (int m = 0; m < n - 2; ++m) lam1[d][m] = symbol_1d(pi * (m + 1) / ((n - 1) * h), h, opt.symbol);
                break;
            case PoissonBoundary::neumann:
                tn[d] = n, from[d] = 0, kf[d] = kb[d] = R2RKind::dct1, norm *= 2.0 * (n - 1);
                lam1[d].resize(n);
                for (int m = 0; m < n; ++m) lam1[d][m] = symbol_1d(pi * m / ((n - 1) * h), h, opt.symbol);
                break;
            case PoissonBoundary::unbounded: break;
            }
        }
        const std::span<const int> dims(tn.data(), D);
        fwd = FftPlan::r2r(dims, kf, opt.rigour);
        bwd = FftPlan::r2r(dims, kb, opt.rigour);
        rbuf.reset(fwd.real_size());
        inv_symbol.reset(fwd.real_size());
        for_each_row<D>(tn, [&](const Index<D>& r) {
            std::size_t base = 0, st = 1;
            double rest = 0;
            for (int d = 0; d < D; ++d) {
                base += std::size_t(r[d]) * st;
                st *= std::size_t(tn[d]);
                if (d > 0) rest += lam1[d][r[d]];
            }
            for (int m = 0; m < tn[0]; ++m) {
                const double lam = rest + lam1[0][m];
                inv_symbol[base + m] = lam > 0 ? 1.0 / (lam * norm) : 0.0;
            }
        });
    }

    void setup_unbounded(std::span<const int>) {
        const int order = opt.order == 0 ? 6 : opt.order;
        require(D >= 2, "PoissonSolver", "unbounded solves are 2D or 3D");
        require(D == 2 ? (order % 2 == 0 && order >= 2 && order <= 10) : (order == 2 || order == 4), "PoissonSolver",
                "unbounded kernel order ", order, D == 2 ? " (allowed 2, 4, 6, 8, 10)" : " (allowed 2, 4)");
        for (int d = 0; d < D; ++d) tn[d] = fft_friendly_size(2 * grid.n[d] - 1);
        const std::span<const int> dims(tn.data(), D);
        fwd = FftPlan::r2c(dims, opt.rigour);
        bwd = FftPlan::c2r(dims, opt.rigour);
        rbuf.reset(fwd.real_size());
        cbuf.reset(fwd.complex_size());
        green.reset(fwd.complex_size());
        const double sigma = opt.sigma_cells * grid.h[0];
        sample_kernel<D>(tn, grid, rbuf.data(), [&](const std::array<double, D>& x) {
            double r2 = 0;
            for (double v : x) r2 += v * v;
            return D == 2 ? green_2d(std::sqrt(r2), sigma, order) : green_3d(std::sqrt(r2), sigma, order);
        });
        fwd.execute_r2c(rbuf.data(), green.data());
        const double scale = grid.cell_volume() / double(prod<D>(tn));
        for (std::size_t i = 0; i < green.size(); ++i) green[i] *= scale;
    }

    void solve(const MeshView<D>& f, int cf, const MeshView<D>& psi, int cpsi) {
        for (int d = 0; d < D; ++d)
            require(f.n[d] == grid.n[d] && psi.n[d] == grid.n[d], "PoissonSolver::solve", "axis ", d,
                    ": mesh has ", f.n[d], " / ", psi.n[d], " nodes, the solver ", grid.n[d]);
        std::array<int, D> count = grid.n;
        if (mode == Mode::r2r)
            for (int d = 0; d < D; ++d) count[d] = tn[d];
        if (mode == Mode::unbounded) std::fill(rbuf.data(), rbuf.data() + rbuf.size(), 0.0);
        gather_box<D>(f, cf, from, count, rbuf.data(), tn);
        if (mode == Mode::r2r) {
            fwd.execute_r2r(rbuf.data(), rbuf.data());
            const std::ptrdiff_t n = std::ptrdiff_t(rbuf.size());
#pragma omp parallel for schedule(static)
            for (std::ptrdiff_t i = 0; i < n; ++i) rbuf[i] *= inv_symbol[i];
            bwd.execute_r2r(rbuf.data(), rbuf.data());
        } else {
            fwd.execute_r2c(rbuf.data(), cbuf.data());
            const std::ptrdiff_t n = std::ptrdiff_t(cbuf.size());
            if (mode == Mode::periodic) {
#pragma omp parallel for schedule(static)
                for (std::ptrdiff_t i = 0; i < n; ++i) cbuf[i] *= inv_symbol[i];
            } else {
#pragma omp parallel for schedule(static)
                for (std::ptrdiff_t i = 0; i < n; ++i) cbuf[i] *= green[i];
            }
            bwd.execute_c2r(cbuf.data(), rbuf.data());
        }
        if (mode == Mode::r2r)
            for (int d = 0; d < D; ++d)
                if (bc[d] == PoissonBoundary::dirichlet) {
                    // wall nodes: ψ = 0
                    Index<D> c0 = grid.n, at{};
                    c0[d] = 1;
                    AlignedBuffer<double> zero(prod<D>(c0));
                    scatter_box<D>(zero.data(), c0, 1.0, psi, cpsi, at, c0);
                    at[d] = grid.n[d] - 1;
                    scatter_box<D>(zero.data(), c0, 1.0, psi, cpsi, at, c0);
                }
        scatter_box<D>(rbuf.data(), tn, 1.0, psi, cpsi, from, count);
    }
};

template <int D>
PoissonSolver<D>::PoissonSolver(const Grid<D>& grid, std::array<PoissonBoundary, D> bc, PoissonOptions options)
    : m(std::make_unique<Impl>()) {
    m->grid = grid;
    m->bc = bc;
    m->opt = options;
    m->setup();
}
template <int D>
PoissonSolver<D>::~PoissonSolver() = default;
template <int D>
PoissonSolver<D>::PoissonSolver(PoissonSolver&&) noexcept = default;
template <int D>
PoissonSolver<D>& PoissonSolver<D>::operator=(PoissonSolver&&) noexcept = default;
template <int D>
void PoissonSolver<D>::solve(const MeshView<D>& f, int cf, const MeshView<D>& psi, int cpsi) {
    m->solve(f, cf, psi, cpsi);
}
template <int D>
const Grid<D>& PoissonSolver<D>::grid() const noexcept {
    return m->grid;
}

// ------------------------------------------------------------------------------------ Biot–Savart

template <int D>
struct BiotSavart<D>::Impl {
    static constexpr int nw = D == 2 ? 1 : 3; // vorticity components
    Grid<D> grid;
    std::array<PoissonBoundary, D> bc;
    Options opt;
    enum class Mode { periodic, unbounded, walls } mode;
    std::array<int, D> tn{};
    FftPlan fwd, bwd;
    std::array<AlignedBuffer<double>, 3> rbuf;
    std::array<AlignedBuffer<Complex>, 3> wk; // ω̂ per component
    std::array<AlignedBuffer<Complex>, 3> uk; // û per component
    std::array<AlignedBuffer<Complex>, 3> kernel; // unbounded: K̂_d × h^D / N
    AlignedBuffer<double> inv_k2;                 // periodic: 1/(|k|² N), 0 at k = 0
    std::array<std::vector<double>, D> hou_li_factor; // per axis, by |mode number| (project)
    double hou_li_order = 0;                           // the order hou_li_factor was built for
    std::vector<double> row_div, row_w;               // project: per-row sums of |k·ω̂|², |ω̂|²
    std::unique_ptr<PoissonSolver<D>> poisson;    // walls
    MeshField<D> psi;

    void setup() {
        check_grid_bc(grid, bc, "BiotSavart");
        bool walls = false;
        for (int d = 0; d < D; ++d) {
            walls = walls || bc[d] == PoissonBoundary::dirichlet || bc[d] == PoissonBoundary::neumann;
            require(bc[d] != PoissonBoundary::neumann, "BiotSavart", "axis ", d,
                    ": walls take ψ = 0 (boundary 'dirichlet'); 'neumann' is for scalar Poisson problems");
        }
        mode = walls ? Mode::walls : bc[0] == PoissonBoundary::unbounded ? Mode::unbounded : Mode::periodic;
        if (mode == Mode::walls) {
            require(D == 2, "BiotSavart", "walls are supported in 2D (stream function); 3D needs periodic or unbounded");
            require(opt.fd_order == 2 || opt.fd_order == 4, "BiotSavart", "fd_order ", opt.fd_order, " (allowed 2, 4)");
            PoissonOptions po;
            po.rigour = opt.rigour;
            poisson = std::make_unique<PoissonSolver<D>>(grid, bc, po);
            psi.reset(grid, 1, opt.fd_order / 2);
            return;
        }
        if (mode == Mode::periodic) {
            tn = grid.n;
        } else {
            for (int d = 0; d < D; ++d) tn[d] = fft_friendly_size(2 * grid.n[d] - 1);
        }
        const std::span<const int> dims(tn.data(), D);
        fwd = FftPlan::r2c(dims, opt.rigour);
        bwd = FftPlan::c2r(dims, opt.rigour);
        for (int c = 0; c < 3; ++c) {
            if (c < D || c < nw) rbuf[c].reset(fwd.real_size());
            if (c < nw) wk[c].reset(fwd.complex_size());
            if (c < D) uk[c].reset(fwd.complex_size());
        }
        const double norm = 1.0 / double(prod<D>(tn));
        if (mode == Mode::periodic) {
            std::array<double, D> L;
            for (int d = 0; d < D; ++d) L[d] = grid.length(d);
            Spectrum<D> s(tn, L);
            inv_k2.reset(fwd.complex_size());
            for_each_mode(s, [&](std::size_t i, const std::array<double, D>&, double k2, bool) {
                inv_k2[i] = k2 > 0 ? norm / k2 : 0.0;
            });
            return;
        }
        // Unbounded: velocity kernels K_d sampled on the padded grid.
        int order = opt.order;
        if (D == 3 && order == 0) order = 4;
        require(D == 2 ? (order == 0 || (order % 2 == 0 && order >= 2 && order <= 10)) : (order == 2 || order == 4),
                "BiotSavart", "unbounded kernel order ", order,
                D == 2 ? " (allowed 0 = spectral, 2, 4, 6, 8, 10)" : " (allowed 2, 4)");
        const double sigma = opt.sigma_cells * grid.h[0];
        const double kc = pi / grid.h[0];
        const double scale = grid.cell_volume() * norm;
        for (int d = 0; d < D; ++d) {
            kernel[d].reset(fwd.complex_size());
            sample_kernel<D>(tn, grid, rbuf[0].data(), [&](const std::array<double, D>& x) {
                double r2 = 0;
                for (double v : x) r2 += v * v;
                if (r2 == 0) return 0.0;
                const double r = std::sqrt(r2);
                if constexpr (D == 2) {
                    // u = (−y, x) q/(2π r²) * ω : K_x = −y q/(2πr²), K_y = x q/(2πr²)
                    const double q = q_2d(r, sigma, order, kc);
                    return (d == 0 ? -x[1] : x[0]) * q / (2 * pi * r2);
                } else {
                    // K = −x q/(4π r³)
                    return -x[d] * q_3d(r, sigma, order) / (4 * pi * r2 * r);
                }
            });
            fwd.execute_r2c(rbuf[0].data(), kernel[d].data());
            for (std::size_t i = 0; i < kernel[d].size(); ++i) kernel[d][i] *= scale;
        }
    }

    void velocity(const MeshView<D>& w, const MeshView<D>& u) {
        require(w.ncomp >= nw && u.ncomp >= D, "BiotSavart::velocity", "needs ", nw, " vorticity and ", D,
                " velocity components, got ", w.ncomp, " and ", u.ncomp);
        for (int d = 0; d < D; ++d)
            require(w.n[d] == grid.n[d] && u.n[d] == grid.n[d], "BiotSavart::velocity", "axis ", d, ": meshes have ",
                    w.n[d], " / ", u.n[d], " nodes, the solver ", grid.n[d]);
        if (mode == Mode::walls) {
            if constexpr (D == 2) {
                auto pv = psi.view();
                poisson->solve(w, 0, pv, 0);
                GhostRules<D> rules = ghost_rules(grid, Ghost::odd); // ψ = 0 on the walls
                fill_ghosts(pv, 0, rules);
                // u = ∂ψ/∂y, v = −∂ψ/∂x
                derivative<D>(grid, pv, 0, 1, u, 0, opt.fd_order);
                derivative<D>(grid, pv, 0, 0, u, 1, opt.fd_order);
                for_each_row<D>(grid.n, [&](const Index<D>& r) {
                    real* v = u.comp(1) + u.offset(r);
                    for (int i = 0; i < grid.n[0]; ++i) v[i] = -v[i];
                });
            }
            return;
        }
        const Index<D> zero{};
        for (int c = 0; c < nw; ++c) {
            if (mode == Mode::unbounded) std::fill(rbuf[0].data(), rbuf[0].data() + rbuf[0].size(), 0.0);
            gather_box<D>(w, c, zero, grid.n, rbuf[0].data(), tn);
            fwd.execute_r2c(rbuf[0].data(), wk[c].data());
        }
        const std::ptrdiff_t nk = std::ptrdiff_t(fwd.complex_size());
        if (mode == Mode::periodic) {
            std::array<double, D> L;
            for (int d = 0; d < D; ++d) L[d] = grid.length(d);
            Spectrum<D> s(tn, L);
            const Complex I(0, 1);
            for_each_mode(s, [&](std::size_t i, const std::array<double, D>& k, double, bool nyq) {
                const double f = nyq ? 0.0 : inv_k2[i]; // i k is ambiguous at the Nyquist modes
                if constexpr (D == 2) {
                    const Complex wi = wk[0][i] * f;
                    uk[0][i] = I * k[1] * wi;
                    uk[1][i] = -I * k[0] * wi;
                } else {
                    const Complex a = wk[0][i] * f, b = wk[1][i] * f, c = wk[2][i] * f;
                    uk[0][i] = I * (k[1] * c - k[2] * b);
                    uk[1][i] = I * (k[2] * a - k[0] * c);
                    uk[2][i] = I * (k[0] * b - k[1] * a);
                }
            });
        } else {
#pragma omp parallel for schedule(static)
            for (std::ptrdiff_t i = 0; i < nk; ++i) {
                if constexpr (D == 2) {
                    uk[0][i] = kernel[0][i] * wk[0][i];
                    uk[1][i] = kernel[1][i] * wk[0][i];
                } else {
                    const Complex kx = kernel[0][i], ky = kernel[1][i], kz = kernel[2][i];
                    uk[0][i] = ky * wk[2][i] - kz * wk[1][i];
                    uk[1][i] = kz * wk[0][i] - kx * wk[2][i];
                    uk[2][i] = kx * wk[1][i] - ky * wk[0][i];
                }
            }
        }
        for (int d = 0; d < D; ++d) {
            bwd.execute_c2r(uk[d].data(), rbuf[0].data());
            scatter_box<D>(rbuf[0].data(), tn, 1.0, u, d, zero, grid.n);
        }
    }

    /// ∂_j u_i = F⁻¹[i k_j û_i] into component D i + j of G, û = i k × ω̂/|k|² from the ω̂ of the
    /// last velocity() (its û are gone: FFTW's multi-dimensional c2r overwrites its input).
    void gradient(const MeshView<D>& G) {
        require(mode == Mode::periodic, "BiotSavart::velocity", "the spectral velocity gradient needs a periodic mesh");
        require(G.ncomp >= D * D, "BiotSavart::velocity", "the gradient needs ", D * D, " components, got ", G.ncomp);
        std::array<double, D> L;
        for (int d = 0; d < D; ++d) L[d] = grid.length(d);
        Spectrum<D> s(tn, L);
        const Complex I(0, 1);
        const Index<D> zero{};
        for (int i = 0; i < D; ++i)
            for (int j = 0; j < D; ++j) {
                for_each_mode(s, [&](std::size_t m, const std::array<double, D>& k, double, bool nyq) {
                    Complex ui;
                    if constexpr (D == 2) ui = (i == 0 ? I * k[1] : -I * k[0]) * wk[0][m];
                    else {
                        const int a = (i + 1) % 3, b = (i + 2) % 3; // (k × ω̂)_i = k_a ω̂_b − k_b ω̂_a
                        ui = I * (k[a] * wk[b][m] - k[b] * wk[a][m]);
                    }
                    uk[0][m] = nyq ? Complex(0) : I * k[j] * ui * inv_k2[m];
                });
                bwd.execute_c2r(uk[0].data(), rbuf[0].data());
                scatter_box<D>(rbuf[0].data(), tn, 1.0, G, D * i + j, zero, grid.n);
            }
    }

    /// ω̂ ← ω̂ − k (k·ω̂)/|k|², and ω̂ = 0 at the Nyquist modes (3D periodic).
    double project(const MeshView<D>& w, SpectralFilter filter, double order) {
        if constexpr (D == 3) {
            require(mode == Mode::periodic, "BiotSavart::project", "needs a periodic mesh (all axes)");
            require(w.ncomp >= 3, "BiotSavart::project", "needs 3 vorticity components, got ", w.ncomp);
            const Index<D> zero{};
            for (int c = 0; c < 3; ++c) {
                gather_box<D>(w, c, zero, grid.n, rbuf[0].data(), tn);
                fwd.execute_r2c(rbuf[0].data(), wk[c].data());
            }
            std::array<double, D> L;
            for (int d = 0; d < D; ++d) L[d] = grid.length(d);
            Spectrum<D> s(tn, L);
            const double norm = 1.0 / double(prod<D>(tn));
            const bool hou_li = filter == SpectralFilter::hou_li;
            require(!hou_li || (order > 0 && std::isfinite(order)), "BiotSavart::project", "filter order ", order,
                    " (allowed: > 0)");
            if (hou_li && hou_li_order != order) {
                hou_li_order = order;
                for (int d = 0; d < D; ++d) {
                    hou_li_factor[d].clear();
                    for (int m = 0; m <= tn[d] / 2; ++m) {
                        const double k = m * s.dk[d]; // as Spectrum forms k
                        hou_li_factor[d].push_back(std::exp(-36 * std::pow(std::abs(k) / (s.dk[d] * (tn[d] / 2)), order)));
                    }
                }
            }
            // Σ|k·ω̂|² and Σ|ω̂|² over the full spectrum (the r2c half counts the modes 0 < k_x < n/2
            // twice), per row of the half spectrum: summed in a fixed order afterwards.
            const std::size_t rows = wk[0].size() / std::size_t(s.c[0]);
            row_div.assign(rows, 0.0), row_w.assign(rows, 0.0);
            for_each_mode(s, [&](std::size_t i, const std::array<double, D>& k, double k2, bool nyq) {
                const std::size_t row = i / std::size_t(s.c[0]);
                const int m0 = int(i % std::size_t(s.c[0]));
                const double mult = (m0 == 0 || 2 * m0 == tn[0]) ? 1.0 : 2.0;
                const Complex kw = k[0] * wk[0][i] + k[1] * wk[1][i] + k[2] * wk[2][i]; // k·ω̂
                row_div[row] += mult * std::norm(kw);
                row_w[row] += mult * (std::norm(wk[0][i]) + std::norm(wk[1][i]) + std::norm(wk[2][i]));
                if (nyq) {
                    for (int c = 0; c < 3; ++c) wk[c][i] = 0;
                    return;
                }
                double f = norm;
                if (hou_li)
                    for (int d = 0; d < D; ++d) f *= hou_li_factor[d][std::size_t(std::lround(std::abs(k[d]) / s.dk[d]))];
                const Complex a = kw * (k2 > 0 ? 1 / k2 : 0.0);
                for (int c = 0; c < 3; ++c) wk[c][i] = (wk[c][i] - k[c] * a) * f;
            });
            for (int c = 0; c < 3; ++c) {
                bwd.execute_c2r(wk[c].data(), rbuf[0].data());
                scatter_box<D>(rbuf[0].data(), tn, 1.0, w, c, zero, grid.n);
            }
            double div = 0, ww = 0;
            for (std::size_t r = 0; r < rows; ++r) div += row_div[r], ww += row_w[r];
            return ww > 0 ? std::sqrt(div / ww) : 0.0;
        }
        return 0;
    }
};

template <int D>
BiotSavart<D>::BiotSavart(const Grid<D>& grid, std::array<PoissonBoundary, D> bc, Options options)
    : m(std::make_unique<Impl>()) {
    m->grid = grid;
    m->bc = bc;
    m->opt = options;
    m->setup();
}
template <int D>
BiotSavart<D>::~BiotSavart() = default;
template <int D>
BiotSavart<D>::BiotSavart(BiotSavart&&) noexcept = default;
template <int D>
BiotSavart<D>& BiotSavart<D>::operator=(BiotSavart&&) noexcept = default;
template <int D>
void BiotSavart<D>::velocity(const MeshView<D>& w, const MeshView<D>& u) {
    m->velocity(w, u);
}
template <int D>
void BiotSavart<D>::velocity(const MeshView<D>& w, const MeshView<D>& u, const MeshView<D>& grad) {
    m->velocity(w, u);
    m->gradient(grad);
}
template <int D>
double BiotSavart<D>::project(const MeshView<D>& w, SpectralFilter filter, double order) {
    return m->project(w, filter, order);
}

template class PoissonSolver<1>;
template class PoissonSolver<2>;
template class PoissonSolver<3>;
template class BiotSavart<2>;
template class BiotSavart<3>;

} // namespace pmf::kernels
