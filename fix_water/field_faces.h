/* The faces of fix water/field's grid (docs/method.md s.11): the load of the field on each wall
   and the faces' share of the nodes' volume changes, the transpose of those loads.

   A face f carries phi_fi A_f per node, phi_fi = int_f N_i dA / A_f (the end function along the
   face's axis times the other axes' integrals, box fractions), and, with consistent loads, a
   correction delta_fi (m2) that makes the field's net force on grains and walls vanish for every
   p: the grains integrate each grad N_i only approximately (w_g at their centres; fewer grains
   within a radius of a wall), G_i = sum_g w_g <grad N_i> = int grad N_i dV + D_i, and the walls
   take D_i: along axis d, delta_hi,i - delta_lo,i = D_i,d, split by the node's place xi_i along d
   (xi_i D_i,d to the hi face, (1 - xi_i) D_i,d to the lo one), less the node-volume share of the
   sum, V_i / V sum_j xi_j D_j,d, so that sum_i delta_fi = 0 and the nodes' volume changes still
   add up to the box's. A uniform p is untouched (sum_i delta_fi = 0): it pushes on no grain and
   loads each wall with p A. */
#ifndef FIX_WATER_FIELD_FACES_H
#define FIX_WATER_FIELD_FACES_H

#include "field_basis.h"

#include <vector>

namespace LAMMPS_NS {

struct FieldFaces {
  int nfun[3] = {0, 0, 0}, nnode = 0;
  std::vector<double> phi, delta;    // 6 x nnode

  int node(int a, int b, int c) const { return (a * nfun[1] + b) * nfun[2] + c; }
  int function_index(int i, int d) const
  {
    int c = i % nfun[2], b = (i / nfun[2]) % nfun[1], a = i / (nfun[2] * nfun[1]);
    return d == 0 ? a : d == 1 ? b : c;
  }

  void setup(const FieldAxis *axis)
  {
    nnode = 1;
    for (int d = 0; d < 3; d++) {
      nfun[d] = axis[d].functions();
      nnode *= nfun[d];
    }
    phi.assign(6 * nnode, 0.0);
    delta.assign(6 * nnode, 0.0);
    for (int f = 0; f < 6; f++) {
      int d = f / 2, end = (f % 2) ? nfun[d] - 1 : 0;
      for (int i = 0; i < nnode; i++) {
        if (function_index(i, d) != end) continue;
        double v = 1.0;
        for (int e = 0; e < 3; e++)
          if (e != d) v *= axis[e].integral(function_index(i, e));
        phi[f * nnode + i] = v;
      }
    }
  }

  // delta from the grains' integrals G (3 x nnode, component-major per node: G[3 i + d]) on box
  void correct(const FieldAxis *axis, const std::vector<double> &g, const double *box)
  {
    double len[3];
    for (int d = 0; d < 3; d++) len[d] = box[2 * d + 1] - box[2 * d];
    for (int d = 0; d < 3; d++) {
      int lo = 2 * d, hi = 2 * d + 1;
      double area = len[(d + 1) % 3] * len[(d + 2) % 3], shared = 0.0;
      std::vector<double> defect(nnode), place(nnode), volume(nnode);
      for (int i = 0; i < nnode; i++) {
        double exact = area * (phi[hi * nnode + i] - phi[lo * nnode + i]);    // int dN_i/dx_d dV
        defect[i] = g[3 * i + d] - exact;
        int j = function_index(i, d);
        place[i] = axis[d].greville(j);
        volume[i] = axis[0].integral(function_index(i, 0)) * axis[1].integral(function_index(i, 1)) *
            axis[2].integral(function_index(i, 2));
        shared += place[i] * defect[i];
      }
      for (int i = 0; i < nnode; i++) {
        delta[hi * nnode + i] = place[i] * defect[i] - volume[i] * shared;
        delta[lo * nnode + i] = -(1.0 - place[i]) * defect[i] - volume[i] * shared;
      }
    }
  }

  void clear_correction() { delta.assign(6 * nnode, 0.0); }

  // the face loads (N, outward on each wall) of the nodal pressures p on box
  void loads(const std::vector<double> &p, const double *box, double *out) const
  {
    for (int f = 0; f < 6; f++) {
      int d = f / 2;
      double area = (box[2 * ((d + 1) % 3) + 1] - box[2 * ((d + 1) % 3)]) *
          (box[2 * ((d + 2) % 3) + 1] - box[2 * ((d + 2) % 3)]);
      double sum = 0.0;
      for (int i = 0; i < nnode; i++) sum += p[i] * (area * phi[f * nnode + i] + delta[f * nnode + i]);
      out[f] = sum;
    }
  }

  // the faces' share of the nodes' volume changes from box0 to box1 (added to dv), the box's change
  // split per axis with the areas of the start and the end in turn (dLx Ly Lz + Lx' dLy Lz +
  // Lx' Ly' dLz: exact); returns the field's work on the faces, sum_i p_i dV_i
  double volumes(const double *box0, const double *box1, const std::vector<double> &p, double *dv) const
  {
    double l0[3], l1[3];
    for (int d = 0; d < 3; d++) {
      l0[d] = box0[2 * d + 1] - box0[2 * d];
      l1[d] = box1[2 * d + 1] - box1[2 * d];
    }
    double area[3] = {l0[1] * l0[2], l1[0] * l0[2], l1[0] * l1[1]};
    double work = 0.0;
    for (int f = 0; f < 6; f++) {
      double move = (f % 2) ? box1[f] - box0[f] : box0[f] - box1[f];    // outward
      if (move == 0.0) continue;
      for (int i = 0; i < nnode; i++) {
        double v = move * (area[f / 2] * phi[f * nnode + i] + delta[f * nnode + i]);
        dv[i] += v;
        work += p[i] * v;
      }
    }
    return work;
  }
};

}    // namespace LAMMPS_NS

#endif
