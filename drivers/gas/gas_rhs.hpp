// Right-hand sides on the mesh, for the two methods of drivers/gas.
//
// PIC: what is not transport, by centred second-order differences,
//   R_ρ = 0,  R_m = −∇p + ∇·τ,  R_E = −∇·(p u) + ∇·(τ u) − ∇·q
// pressure_rhs assigns −∇p and −∇·(pu) (kernels/operators.hpp gradient()/divergence(), order 2);
// add_viscous adds the viscous and heat terms in flux form.
//
// TVD: tvd_rhs assigns R = −Σ_a (F_{i+½} − F_{i−½})/h_a, add_viscous adds the same viscous terms;
// MUSCL reconstruction of the
// primitives (ρ, u, p) limited by minmod / van Leer / MC, and HLLC fluxes (Toro §10.4; wave speeds
// of Einfeldt / Batten et al.: S_L = min(u_L − c_L, ũ − c̃), S_R = max(u_R + c_R, ũ + c̃), Roe
// averages). Second order in space away from extrema, TVD in 1D under SSP Runge–Kutta.
//
// Viscous and heat fluxes (add_viscous), the same for both methods, on the faces between
// neighbouring nodes: normal derivatives compact, (q_{i+1} − q_i)/h, tangential derivatives the
// average of the two nodes' centred ones; τ = μ(∇u + ∇uᵀ − ⅔(∇·u)I), q = −k∇θ with θ = p/ρ,
// k = γμ/((γ − 1)Pr). The divergence of face fluxes telescopes, so momentum and energy are
// conserved exactly in a periodic box, and the compact normal stencil damps odd–even modes.
//
// All inputs need 2 filled ghost layers (state and primitives, gas_state.hpp).
#pragma once
#include "drivers/gas/gas_state.hpp"

namespace pmf::drivers::gas {

enum class Limiter { minmod, van_leer, mc };
Limiter parse_limiter(std::string_view s);

/// Scratch meshes the right-hand sides need (same grid and ghosts as the state).
template <int D>
struct RhsScratch {
    MeshField<D> flux;   ///< face fluxes of one axis, ncomp<D> components
    MeshField<D> pu;     ///< p·u_d (D components), PIC only
    MeshField<D> sound;  ///< sound speed (dissipation)
    void reset(const Grid<D>& g, int ghosts) {
        flux.reset(g, ncomp<D>, ghosts);
        pu.reset(g, D, ghosts);
        sound.reset(g, 1, ghosts);
    }
};

/// r (ncomp<D> components) = inviscid PIC right-hand side; u: state, w: primitives (gas_state.hpp).
template <int D>
void pressure_rhs(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas,
                RhsScratch<D>& s);

/// r = inviscid PIC right-hand side in flux form through an acoustic Riemann solver (the
/// pressure part of a Lagrange-projection scheme): on every face, from MUSCL-reconstructed normal
/// velocity, pressure and density (limiter `lim`), impedances Z = ρc,
///   u* = (Z_L u_L + Z_R u_R − (p_R − p_L))/(Z_L + Z_R),
///   p* = (Z_R p_L + Z_L p_R − Z_L Z_R (u_R − u_L))/(Z_L + Z_R),
/// momentum flux p* (normal component), energy flux p* u*; R = −Σ_a (F_{i+½} − F_{i−½})/h_a.
/// Centred where the reconstruction is continuous, upwind-dissipative at jumps.
template <int D>
void acoustic_rhs(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas,
                  Limiter lim, const Boundaries<D>& b, RhsScratch<D>& s);

/// r = inviscid TVD right-hand side (MUSCL–HLLC flux differences).
template <int D>
void tvd_rhs(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas,
             Limiter lim, const Boundaries<D>& b, RhsScratch<D>& s);

/// r[m], r[E] += viscous stress and heat-flux divergence (effects as in `gas`).
template <int D>
void add_viscous(const Grid<D>& g, const MeshView<D>& w, const MeshView<D>& r, const Gas& gas, const Boundaries<D>& b,
                 RhsScratch<D>& s);

/// On every wall side of `axis`, makes the flux through the face between the boundary node and its
/// image the mirror of the first interior face's: −F for components even at that wall, +F for odd
/// ones. Then the boundary node's update (F_{½} − F_{−½})/h is exactly its half cell's, 2F_{½}/h,
/// and mass and energy telescope to round-off (a no-slip image is not a symmetry of the viscous
/// terms, so the computed wall-face fluxes need not be mirrors by themselves).
template <int D>
void mirror_wall_fluxes(const MeshView<D>& f, int axis, const Boundaries<D>& b, int c0, int c1);

/// r += −(F_{i+½} − F_{i−½})/h_a per axis, F = κ4 λ (1 − χ_f)(U_{i+2} − 3U_{i+1} + 3U_i − U_{i−1}) on every
/// state component: the background fourth-difference dissipation of Jameson–Schmidt–Turkel, with
/// λ = max(|u_a| + c) of the face's two nodes and χ_f = max(χ_i, χ_{i+1}) of the sensor flags (0 or 1
/// per node, laid out like the state with 1+ filled ghost layers; null: 0 everywhere). Conservative;
/// O(h³) in smooth flow.
template <int D>
void add_fourth_order_dissipation(const Grid<D>& g, const MeshView<D>& u, const MeshView<D>& w, const MeshView<D>& r,
                                  const Gas& gas, double kappa4, const MeshView<D>* chi, const Boundaries<D>& b,
                                  RhsScratch<D>& s);

/// HLLC flux of one face along a normal: left/right primitives (ρ, u_n, u_t, p) (1D: u_t = 0);
/// f = (mass, normal momentum, tangential momentum, energy).
void hllc_flux(const double* wl, const double* wr, double gamma, double* f);

} // namespace pmf::drivers::gas
