// Test helper: the eigenbasis ADF_t needs on a mesh (cotan L, Voronoi M, adf_eigenbasis).
#pragma once
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/spectral/laplacian.h"

namespace turnstyle::testing {

inline Result<Eigenbasis> adf_basis_of(const Mesh& mesh, double t) {
  TS_ASSIGN_OR_RETURN(auto L, cotan_laplacian(mesh));
  TS_ASSIGN_OR_RETURN(auto M, mass_matrix(mesh));
  return adf_eigenbasis(L.L, M, t);
}

}  // namespace turnstyle::testing
