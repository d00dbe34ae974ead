// Formulation floors of the 3D M'4 lattice kernels (floor_kernels.cpp, AVX-512 only): the inner
// loops of p2m/3d/mp4 and m2p3/3d/mp4 alone, on a set where every batch of 8 particles is a
// lattice, with none of the engine's control flow (no domain or lattice checks, spread batches,
// tiles or threads), and none of its prefetches: on the same set the engine's P2M, which
// prefetches the lines of the next particle row, is faster than p2m_rows (floor/3d/mp4/engine_p2m
// in floor_bench.cpp); its M2P3 is slower than m2p3_rows by what its control flow costs.
#pragma once
#include "engine/config.hpp"

#include <cstddef>

namespace pmf::bench::floor {

/// A lattice of n³ particles (x fastest, every batch of 8 a lattice as located) on a mesh with
/// h = 1 and node 0 at the origin; mesh[c] points at node 0 of component c (rows 64-byte aligned).
struct Args {
    const real* pos[3];
    const real* q;
    std::size_t count;
    real* mesh[3];
    std::ptrdiff_t sy, sz;
    real* out[3];
    real* sink; ///< receives a sum of what a variant computed, so that nothing is optimised away
};

/// Location and weights of every batch only.
void locate(const Args& a);
/// The engine's P2M row formulation: 16 rows of lane slides (scatter_row_scaled) per batch, into
/// the mesh in memory order (rows = true) or into one 4-row footprint that stays in L1.
void p2m_rows(const Args& a, bool mesh_order);
/// p2m_rows' arithmetic alone: each row's two segments (row_segments_of) are added into eight
/// registers instead of the mesh, so no load or store of the mesh remains.
void p2m_rows_nostore(const Args& a);
/// The engine's M2P3 formulation: per row and component, the aligned vectors and their windows
/// (valignq), 4 FMAs; from the mesh in memory order or from one footprint in L1. With windows =
/// false, one aligned load per row and component stands in for the four windows: the loads and
/// FMAs alone (not an interpolation).
void m2p3_rows(const Args& a, bool mesh_order, bool windows);

/// What the vector pipes sustain: `iterations` rounds of 12 independent zmm chains of FMAs (ops =
/// 1), of valignq (ops = 2), or of both interleaved (ops = 3), 12 or 24 operations a round; the
/// two instructions the M'4 lattice rows are made of (P2M's shifts and FMAs, M2P's windows and
/// FMAs); ops = 0: one chain of dependent integer adds (one a cycle), whose rate is the clock.
/// Returns a value to sink.
real pipes(int ops, long iterations);

} // namespace pmf::bench::floor
