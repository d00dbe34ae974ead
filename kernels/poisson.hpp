// FFT Poisson solvers and Biot–Savart on uniform meshes, 2D and 3D, for −Δψ = f.
//
// Boundaries, per axis:
//   periodic   r2c/c2r (all axes periodic) or halfcomplex r2r (mixed with walls)
//   dirichlet  ψ = 0 on both end nodes: DST-I (RODFT00) of the interior nodes
//   neumann    ∂ψ/∂n = 0 on both end nodes: DCT-I (REDFT00) of all nodes
//   unbounded  free space (every axis): Hockney & Eastwood (1981) zero padding to ≥ 2n − 1 points
//              per axis, discrete convolution with a regularised Green's function G_σ sampled on the
//              mesh, ψ_i = Σ_j G_σ(x_i − x_j) f_j h^D.
// Symbols on periodic/wall axes: `spectral` (|k|²), or the 2nd/4th order finite-difference
// Laplacian (`fd2`: (2/h)² sin²(kh/2); `fd4`: (2/h)² [sin² + sin⁴/3](kh/2)) — consistent with the
// mesh operators, and the way to see a finite observed order in the tests.
//
// Regularised free-space kernels (Hejlesen, Rasmussen, Chatelain, Walther 2013, J. Comput. Phys.
// 252; Beale & Majda 1985): smoothing ζ_σ of order 2m = Gaussian × generalised Laguerre polynomial,
// t = r²/(2σ²), σ = `sigma_cells`·h:
//   2D  q(r) = 1 − e^{−t} L_{m−1}(t)      (fraction of ζ inside r; velocity kernel (−y, x) q/(2πr²))
//       G(r) = −(1/2π)[ln r + ½E1(t) + ½ Σ_{k=1}^{m−1} (−1)^k C(m−1,k)/k e^{−t} Σ_{j<k} t^j/j!]
//       spectral: q(r) = 1 − J0(k_c r), k_c = π/h — the kernel of the band-limited delta; for a
//       field resolved on the mesh the discrete convolution is then exact to round-off.
//   3D  order 2: G = erf(√t)/(4πr),                  q = erf(√t) − (2/√π)√t e^{−t}
//       order 4: G = [erf(√t) + √t e^{−t}/√π]/(4πr),  q = erf(√t) − (2/√π)√t e^{−t}(1 − t)
//       velocity kernel K(x) = −x q/(4πr³), u = Σ K(x − y) × ω(y) h³.
#pragma once
#include "engine/fft.hpp"
#include "engine/mesh.hpp"

#include <array>
#include <string_view>
#include <vector>

namespace pmf::kernels {

enum class PoissonBoundary { periodic, dirichlet, neumann, unbounded };
PoissonBoundary parse_poisson_boundary(std::string_view s);
std::string_view to_string(PoissonBoundary b);

enum class Symbol { spectral, fd2, fd4 };

/// Spectral filters applied with BiotSavart::project.
enum class SpectralFilter { none, hou_li };
SpectralFilter parse_spectral_filter(std::string_view s);
Symbol parse_symbol(std::string_view s);

struct PoissonOptions {
    FftRigour rigour = FftRigour::estimate;
    Symbol symbol = Symbol::spectral;
    int order = 0;            ///< unbounded kernel order 2m (2..10 in 2D, 2 or 4 in 3D); 0: spectral in 2D (velocity), 6 for ψ
    double sigma_cells = 2.0; ///< σ/h of the Gaussian kernels
};

/// ψ = (−Δ)^{-1} f on a mesh. The zero mode of periodic/Neumann problems is set to zero
/// (the mean of f is removed).
template <int D>
class PoissonSolver {
  public:
    PoissonSolver(const Grid<D>& grid, std::array<PoissonBoundary, D> bc, PoissonOptions options = {});
    ~PoissonSolver();
    PoissonSolver(PoissonSolver&&) noexcept;
    PoissonSolver& operator=(PoissonSolver&&) noexcept;

    /// Reads component cf of f, writes component cpsi of ψ (interior nodes; ghosts untouched).
    void solve(const MeshView<D>& f, int cf, const MeshView<D>& psi, int cpsi);

    const Grid<D>& grid() const noexcept;

  private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

/// Velocity from vorticity: u = ∇ × ψ, −Δψ = ω (2D: scalar ω, u = (∂yψ, −∂xψ); 3D: vector ω).
/// Periodic: spectral, û = i k × ω̂/|k|². Unbounded: convolution with the regularised velocity kernel.
/// Walls (2D): ψ = 0 on the walls (no through-flow) by the sine transform, u by centred differences
/// of order `fd_order` (2 or 4).
template <int D>
class BiotSavart {
  public:
    struct Options {
        FftRigour rigour = FftRigour::estimate;
        int order = 0;            ///< unbounded: kernel order (2D: 0 = spectral, else 2..10; 3D: 2 or 4)
        double sigma_cells = 2.0;
        int fd_order = 4;         ///< walls: order of the differences for u = ∇⊥ψ
    };
    BiotSavart(const Grid<D>& grid, std::array<PoissonBoundary, D> bc, Options options);
    ~BiotSavart();
    BiotSavart(BiotSavart&&) noexcept;
    BiotSavart& operator=(BiotSavart&&) noexcept;

    /// omega: 1 (2D) or 3 (3D) components; u: D components (interior nodes written).
    void velocity(const MeshView<D>& omega, const MeshView<D>& u);
    /// Periodic: u and its gradient ∂_j u_i (component D i + j of grad), both spectral
    /// (F⁻¹[i k_j û_i], Nyquist modes zero): D² more inverse transforms.
    void velocity(const MeshView<D>& omega, const MeshView<D>& u, const MeshView<D>& grad);

    /// 3D periodic: replaces ω by its solenoidal part, the part the velocity sees,
    /// ω̂ ← ω̂ − k (k·ω̂)/|k|² (Helmholtz projection, exact to round-off in the spectral sense), and
    /// removes the Nyquist modes, which velocity() ignores (i k is ambiguous there): left in ω they
    /// would be stretched without ever acting back on the flow. With `filter` = hou_li the modes are
    /// also multiplied by Π_d exp(−36 (|m_d|/(n_d/2))^order) (m_d the mode number; Hou & Li 2007,
    /// J. Comput. Phys. 226, take order 36: 1 − 1e-10 up to ≈ 0.48 of the Nyquist number, 2.3e-16
    /// at it; a lower order starts earlier and is gentler, e.g. 16: 1 − 5.5e-4 at 0.5, 0.36 at 0.8).
    /// Returns rms(∇·ω)/rms|ω| of the field it was given (spectral; units 1/length).
    double project(const MeshView<D>& omega, SpectralFilter filter = SpectralFilter::none, double order = 36);

  private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

/// Regularised kernels (exposed for tests): 2D/3D Green's function G_σ(r) and the fraction q(r).
double green_2d(double r, double sigma, int order);
double q_2d(double r, double sigma, int order, double kc);
double green_3d(double r, double sigma, int order);
double q_3d(double r, double sigma, int order);

/// Smallest n' ≥ n with no prime factor above 7 (fast FFT sizes).
int fft_friendly_size(int n);

} // namespace pmf::kernels
