/* The faces of fix water/field's grid (docs/method.md s.12): the load of the field on each wall
   and the faces' share of the nodes' volume changes, the transpose of those loads.

   The field extends constantly from the grid's boundary to the walls (the grid is inset from a
   wall on a drained face whose boundary sits at the grains' centres, or by half a layer on an
   axis whose nodes sit at the layers' centres), so wall f carries int_wall p dA with, along each
   other axis e, the extended integrals ext_e(j) = L_e int_0^1 B_j + [j first] inset_lo,e +
   [j last] inset_hi,e (m): a uniform p loads every wall with p A_wall. A face's move u_f (outward)
   adds u_f A_f ext fractions to the nodes on it, the box's change split per axis with the walls'
   areas of the step's start and end in turn (dLx Ly Lz + Lx' dLy Lz + Lx' Ly' dLz: exact), so
   the nodes' volume changes add up to the walls' box change exactly and the field's work on the
   walls is sum_i p_i dV_i.

   With consistent loads each wall also takes what the grains' quadrature leaves of each grad N_i
   (G_i = sum_g w_g <grad N_i> = int grad N_i dV + D_i): along axis d, delta_hi,i - delta_lo,i =
   D_i,d, split by the node's place xi_i along d, less the node-volume share of the sum so that
   sum_i delta_fi = 0; the field's net force on grains and walls then vanishes for every p. */
#ifndef FIX_WATER_FIELD_FACES_H
#define FIX_WATER_FIELD_FACES_H

#include "field_basis.h"

#include <vector>

namespace LAMMPS_NS {

struct FieldFaces {
  int nfun[3] = {0, 0, 0}, nnode = 0;
  std::vector<double> delta;    // 6 x nnode (m2), consistent loads only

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
    delta.assign(6 * nnode, 0.0);
  }

  // ext_e(j) (m) of function j along axis e, the grid box and the walls given
  static double extended(const FieldAxis *axis, int e, int j, const double *box, const double *walls)
  {
    double v = (box[2 * e + 1] - box[2 * e]) * axis[e].integral(j);
    if (j == 0) v += box[2 * e] - walls[2 * e];
    if (j == axis[e].functions() - 1) v += walls[2 * e + 1] - box[2 * e + 1];
    return v;
  }

  // int_wall N_i dA for the nodes on face f (zero elsewhere), into out (nnode)
  void face_integrals(const FieldAxis *axis, int f, const double *box, const double *walls, double *out) const
  {
    int d = f / 2, end = (f % 2) ? nfun[d] - 1 : 0;
    int e1 = (d + 1) % 3, e2 = (d + 2) % 3;
    for (int i = 0; i < nnode; i++)
      out[i] = function_index(i, d) == end ? extended(axis, e1, function_index(i, e1), box, walls) *
              extended(axis, e2, function_index(i, e2), box, walls)
                                          : 0.0;
  }

  // delta from the grains' integrals G (G[3 i + d]) on box
  void correct(const FieldAxis *axis, const std::vector<double> &g, const double *box, const double *walls)
  {
    std::vector<double> lo(nnode), hi(nnode), defect(nnode), place(nnode), volume(nnode);
    for (int d = 0; d < 3; d++) {
      face_integrals(axis, 2 * d, box, walls, lo.data());
      face_integrals(axis, 2 * d + 1, box, walls, hi.data());
      double shared = 0.0, total = 0.0;
      for (int i = 0; i < nnode; i++) {
        defect[i] = g[3 * i + d] - (hi[i] - lo[i]);    // int dN_i/dx_d dV over the grid
        place[i] = axis[d].greville(function_index(i, d));
        volume[i] = axis[0].integral(function_index(i, 0)) * axis[1].integral(function_index(i, 1)) *
            axis[2].integral(function_index(i, 2));
        shared += place[i] * defect[i];
        total += volume[i];
      }
      for (int i = 0; i < nnode; i++) {
        delta[(2 * d + 1) * nnode + i] = place[i] * defect[i] - volume[i] / total * shared;
        delta[2 * d * nnode + i] = -(1.0 - place[i]) * defect[i] - volume[i] / total * shared;
      }
    }
  }

  void clear_correction() { delta.assign(6 * nnode, 0.0); }

  // the face loads (N, outward on each wall) of the nodal pressures p
  void loads(const FieldAxis *axis, const std::vector<double> &p, const double *box, const double *walls,
             double *out) const
  {
    std::vector<double> w(nnode);
    for (int f = 0; f < 6; f++) {
      face_integrals(axis, f, box, walls, w.data());
      double sum = 0.0;
      for (int i = 0; i < nnode; i++) sum += p[i] * (w[i] + delta[f * nnode + i]);
      out[f] = sum;
    }
  }

  // the faces' share of the nodes' volume changes from walls0 to walls1 (added to dv); returns the
  // field's work on the faces, sum_i p_i dV_i
  double volumes(const FieldAxis *axis, const double *walls0, const double *walls1, const double *box,
                 const std::vector<double> &p, double *dv) const
  {
    double l0[3], l1[3];
    for (int d = 0; d < 3; d++) {
      l0[d] = walls0[2 * d + 1] - walls0[2 * d];
      l1[d] = walls1[2 * d + 1] - walls1[2 * d];
    }
    double area[3] = {l0[1] * l0[2], l1[0] * l0[2], l1[0] * l1[1]};
    double work = 0.0;
    std::vector<double> w(nnode);
    for (int f = 0; f < 6; f++) {
      double move = (f % 2) ? walls1[f] - walls0[f] : walls0[f] - walls1[f];    // outward
      if (move == 0.0) continue;
      int d = f / 2;
      double wall_area = l1[(d + 1) % 3] * l1[(d + 2) % 3];
      face_integrals(axis, f, box, walls1, w.data());
      for (int i = 0; i < nnode; i++) {
        double v = move * (area[d] * w[i] / wall_area + delta[f * nnode + i]);
        dv[i] += v;
        work += p[i] * v;
      }
    }
    return work;
  }
};

}    // namespace LAMMPS_NS

#endif
