// FFT plans: owned RAII objects over threaded FFTW (DESIGN.md §2.9).
//
// FFTW is initialised once (threads included); plans are created and destroyed behind one mutex
// (FFTW's planner is not thread-safe) and executed on any 64-byte aligned buffers of the planned
// shape (FFTW's new-array execute). Shapes are given x fastest, as pmf lays out meshes; the last
// FFTW dimension is x, so an r2c plan of n = (nx, ny, nz) produces (nx/2 + 1) × ny × nz complex
// values, x fastest.
//
// Rigour: `estimate` (default) plans by heuristics and gives the same plan — hence bitwise the
// same results — for every run and thread count; `measure` / `patient` time candidate algorithms,
// which is faster but may pick a different algorithm from run to run, so results (and a restart)
// are then reproducible only to round-off.
#pragma once
#include "engine/aligned_buffer.hpp"

#include <array>
#include <complex>
#include <span>
#include <string_view>
#include <vector>

namespace pmf {

enum class FftRigour { estimate, measure, patient };
FftRigour parse_fft_rigour(std::string_view s);
std::string_view to_string(FftRigour r);

using Complex = std::complex<double>;

/// FFTW r2r kinds used by the solvers.
enum class R2RKind {
    r2hc,    ///< periodic axis (halfcomplex), inverse hc2r
    hc2r,
    dst1,    ///< RODFT00: homogeneous Dirichlet on both end nodes (interior nodes only), self-inverse
    dct1,    ///< REDFT00: homogeneous Neumann, end nodes included, self-inverse
};

namespace detail {
struct PlanHandle; // owns an fftw_plan
}

class FftPlan {
  public:
    FftPlan() = default;
    ~FftPlan();
    FftPlan(FftPlan&&) noexcept;
    FftPlan& operator=(FftPlan&&) noexcept;
    FftPlan(const FftPlan&) = delete;
    FftPlan& operator=(const FftPlan&) = delete;

    /// Multi-dimensional real → complex (forward, unnormalised).
    static FftPlan r2c(std::span<const int> n_xfast, FftRigour rigour = FftRigour::estimate);
    /// Multi-dimensional complex → real (backward, unnormalised; destroys its input).
    static FftPlan c2r(std::span<const int> n_xfast, FftRigour rigour = FftRigour::estimate);
    /// Multi-dimensional real → real with one kind per axis (x first).
    static FftPlan r2r(std::span<const int> n_xfast, std::span<const R2RKind> kinds,
                       FftRigour rigour = FftRigour::estimate);

    /// `howmany` complex forward DFTs of length n, unnormalised, rows contiguous one after the other.
    static FftPlan dft_rows(int n, int howmany, FftRigour rigour = FftRigour::estimate);
    void execute_r2c(double* in, Complex* out) const;
    void execute_dft(Complex* in, Complex* out) const;
    void execute_c2r(Complex* in, double* out) const;
    void execute_r2r(double* in, double* out) const;

    bool valid() const noexcept { return m_plan != nullptr; }
    std::size_t real_size() const noexcept { return m_real; }
    std::size_t complex_size() const noexcept { return m_complex; }

  private:
    void* m_plan = nullptr;
    std::size_t m_real = 0, m_complex = 0;
    int m_kind = 0; // 0 r2c, 1 c2r, 2 r2r, 3 dft rows
};

/// DST-I or DCT-I (FFTW's RODFT00 / REDFT00: Y_k = 2 Σ_j X_j sin(π(j+1)(k+1)/(n+1)), resp.
/// X_0 + (−1)^k X_{n−1} + 2 Σ_{0<j<n−1} X_j cos(πjk/(n−1)); unnormalised, self-inverse up to
/// 2(n+1), resp. 2(n−1)) of `rows` contiguous rows of length n at once, by complex FFTs of the
/// odd (DST-I: 0, X, 0, −X reversed; length 2(n+1)) or even (DCT-I: X, X reversed without its
/// ends; length 2(n−1)) extensions, two rows per FFT, one in the real part and one in the
/// imaginary part. An odd real sequence has an imaginary spectrum (Z = −iY) and an even one a
/// real spectrum (Z = Y), so both rows' transforms are read off the parts of the one complex
/// spectrum, with no separation step. FFTW's own r2r pads each row to a real DFT of the same
/// extended length and allocates its buffer on every execution: the x-rows of a 127 × 255 DST-I
/// (x × y) take 111 µs there against ~55 µs here (bench_solvers fft/2d/127x255/dst1/{rows,fftw}
/// time the whole 2D pair).
/// Not reentrant: one execution at a time per object (it owns its work buffers).
class RowTransform {
  public:
    RowTransform() = default;
    RowTransform(R2RKind kind, int n, int rows, FftRigour rigour = FftRigour::estimate);
    /// out[r·n + k] = transform of row r of in (in and out: rows × n; they may be the same array).
    void execute(const double* in, double* out) const;
    R2RKind kind() const noexcept { return m_kind; }
    int length() const noexcept { return m_n; }
    int rows() const noexcept { return m_rows; }
    /// The factor c with T(T(x)) = c x.
    double self_inverse_scale() const noexcept { return m_kind == R2RKind::dst1 ? 2.0 * (m_n + 1) : 2.0 * (m_n - 1); }

  private:
    R2RKind m_kind = R2RKind::dst1;
    int m_n = 0, m_rows = 0, m_len = 0, m_pairs = 0;
    FftPlan m_plan;
    mutable AlignedBuffer<Complex> m_z, m_Z;
};

/// A 2D r2r transform with DST-I or DCT-I on each axis, by rows: the x-rows (RowTransform), a
/// transpose in 32 × 32 blocks, the y-rows. The spectrum comes out y fastest (index k_x n_y +
/// k_y) and `backward` takes it in that order: both kinds are self-inverse, so backward(forward(x))
/// = 4 (n_x ± 1)(n_y ± 1) x, as with FFTW's 2D plan of the same kinds. B2's 127 × 255 DST-I:
/// bench_solvers fft/2d/127x255/dst1/{rows,fftw}.
class RowTransform2D {
  public:
    RowTransform2D() = default;
    RowTransform2D(std::array<R2RKind, 2> kinds, std::array<int, 2> n, FftRigour rigour = FftRigour::estimate);
    /// in: n_x × n_y, x fastest; out: the spectrum, y fastest (may be in).
    void forward(const double* in, double* out) const;
    /// in: a spectrum, y fastest (overwritten); out: n_x × n_y, x fastest. in and out must not overlap.
    void backward(double* in, double* out) const;
    std::size_t size() const noexcept { return std::size_t(m_n[0]) * std::size_t(m_n[1]); }

  private:
    std::array<int, 2> m_n{};
    RowTransform m_x, m_y;
    mutable AlignedBuffer<double> m_work;
};

/// b[i·ny + j] = a[j·nx + i]: an nx × ny array, x fastest, to y fastest (32 × 32 blocks, OpenMP).
void transpose(const double* a, double* b, int nx, int ny);

/// Initialises FFTW's threads once; later calls are no-ops.
void fft_initialise();

} // namespace pmf
