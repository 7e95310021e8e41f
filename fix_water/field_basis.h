/* Shape functions of fix water/field along one axis (docs/method.md s.12): clamped (open-knot)
   B-splines of degree p on the knots 0 (x p+1), 1/n, ..., (n-1)/n, 1 (x p+1) in box fractions u,
   n + p functions: p = 1 the hat functions (trilinear Q1 in 3D), p = 2 quadratic B-splines (C1).
   Outside [0, 1] every function is extended constantly (N constant beyond a wall).

   Two evaluations per grain:
   - at the centre: B_j(u) and dB_j/du;
   - averaged over [u - h, u + h] (the grain's extent, h in fractions):
       mean B_j   = (I_j(u + h) - I_j(u - h)) / 2h,   I_j(u) = int_0^u B_j
       mean B_j'  = (B_j(u + h) - B_j(u - h)) / 2h,
     with I_j from the degree p + 1 splines on the same interior knots (the clamped vector with
     one more end knot): I_j(u) = c_j sum_{k > j} B_{k,p+1}(u), c_j = (t_{j+p+1} - t_j)/(p+1)
     = int_0^1 B_j (de Boor, A Practical Guide to Splines, ch. X). The product of three such
     means is the average of a tensor-product function or its gradient over an axis-aligned
     cube, exactly.
   Values come from the Cox-de Boor recursion (Piegl & Tiller, The NURBS Book, A2.2). */
#ifndef FIX_WATER_FIELD_BASIS_H
#define FIX_WATER_FIELD_BASIS_H

#include <algorithm>
#include <cmath>

namespace LAMMPS_NS {

struct FieldAxis {
  static constexpr int MAXDEG = 3;         // p + 1 for p = 2
  static constexpr int MAXFUN = 8;         // functions one grain touches along one axis
  int degree = 1;                          // p
  int cells = 1;                           // n

  int functions() const { return cells + degree; }

  // t_i of the knot vector clamped for degree q (q + 1 end knots), i in [0, n + 2q]
  double knot(int q, int i) const { return std::min(1.0, std::max(0.0, double(i - q) / cells)); }

  // the knot span of u in [0, 1] on the vector clamped for degree q: q + cell index (u n >= 0: the
  // truncation is the floor, without floor's library call)
  int span(int q, double u) const
  {
    int cell = static_cast<int>(u * cells);
    return q + std::min(std::max(cell, 0), cells - 1);
  }

  // the d + 1 nonzero B_{i,d} at u on the vector clamped for degree q (i = s - d .. s, s = span)
  void basis(int q, int d, int s, double u, double *out) const
  {
    double left[MAXDEG + 1], right[MAXDEG + 1];
    out[0] = 1.0;
    for (int j = 1; j <= d; j++) {
      left[j] = u - knot(q, s + 1 - j);
      right[j] = knot(q, s + j) - u;
      double saved = 0.0;
      for (int r = 0; r < j; r++) {
        double den = right[r + 1] + left[j - r];
        double temp = den > 0.0 ? out[r] / den : 0.0;
        out[r] = saved + right[r + 1] * temp;
        saved = left[j - r] * temp;
      }
      out[j] = saved;
    }
  }

  // B_j and dB_j/du at the centre u (clipped: zero slope outside the box): first function and p + 1 values
  int centre(double u, double *value, double *slope) const
  {
    int p = degree;
    bool outside = u < 0.0 || u > 1.0;
    u = std::min(1.0, std::max(0.0, u));
    int s = span(p, u);
    basis(p, p, s, u, value);
    double lower[MAXDEG + 1] = {0.0};
    basis(p, p - 1, s, u, lower);    // B_{i,p-1} on the same knots, i = s - p + 1 .. s
    for (int k = 0; k <= p; k++) {
      int i = s - p + k;
      double up = (k > 0) ? lower[k - 1] : 0.0;    // B_{i,p-1}
      double down = (k < p) ? lower[k] : 0.0;      // B_{i+1,p-1}
      double a = knot(p, i + p) - knot(p, i), b = knot(p, i + p + 1) - knot(p, i + 1);
      slope[k] = outside ? 0.0 : p * ((a > 0.0 ? up / a : 0.0) - (b > 0.0 ? down / b : 0.0));
    }
    return s - p;
  }

  // B_j(u) for the functions first .. first + count - 1 (zero where not supported), u clipped
  void values_at(double u, int first, int count, double *out) const
  {
    int p = degree;
    u = std::min(1.0, std::max(0.0, u));
    int s = span(p, u);
    double v[MAXDEG + 1];
    basis(p, p, s, u, v);
    for (int k = 0; k < count; k++) {
      int j = first + k - (s - p);
      out[k] = (j >= 0 && j <= p) ? v[j] : 0.0;
    }
  }

  // I_j(u) = int_0^u B_j for the functions first .. first + count - 1, constant extension outside
  void integrals_at(double u, int first, int count, double *out) const
  {
    int p = degree, last = functions() - 1;
    double uc = std::min(1.0, std::max(0.0, u));
    int s = span(p + 1, uc);
    double v[MAXDEG + 2];
    basis(p + 1, p + 1, s, uc, v);    // B_{k,p+1}, k = s - p - 1 .. s
    for (int kk = 0; kk < count; kk++) {
      int j = first + kk;
      double tail = 0.0;    // sum_{k > j} B_{k,p+1}(uc)
      for (int m = 0; m <= p + 1; m++)
        if (s - p - 1 + m > j) tail += v[m];
      double c = (knot(p, j + p + 1) - knot(p, j)) / (p + 1);
      double extra = (u < 0.0 && j == 0) ? u : (u > 1.0 && j == last) ? (u - 1.0) : 0.0;
      out[kk] = c * tail + extra;
    }
  }

  // u clipped to [0, 1]: the functions extend constantly beyond the box
  static double clipped(double u) { return std::min(1.0, std::max(0.0, u)); }

  // degree 1: B_j(u) = max(0, 1 - |x|), x = n u - j with u clipped (the constant extension)
  static double hat(double x) { return std::max(0.0, 1.0 - std::fabs(x)); }

  // degree 1: I_j(u) = int_0^u B_j, the constant extension included (B_0 = 1 below 0, B_n above 1):
  // G(x) / n, x = n u - j with u clipped (t = n u given), G the standard hat's integral from
  // -infinity, less G(0) = 1/2 for the half hat at 0
  double hat_integral(int j, double u, double t) const
  {
    if (j == 0 && u < 0.0) return u;
    double x = t - j;
    double g = x <= -1.0 ? 0.0 : x <= 0.0 ? 0.5 * (x + 1.0) * (x + 1.0) : x <= 1.0 ? 1.0 - 0.5 * (1.0 - x) * (1.0 - x) : 1.0;
    if (j == 0) g -= 0.5;
    double integral = g / cells;
    if (j == cells && u > 1.0) integral += u - 1.0;
    return integral;
  }

  // means of B_j and dB_j/du over [u - h, u + h]: the first function and count; count = -1 when
  // the interval touches more than MAXFUN functions (an extent of several cells)
  int averaged(double u, double h, double *value, double *slope, int &count) const
  {
    int p = degree;
    double hi = u + h, lo = u - h;
    int first = span(p, clipped(lo)) - p;
    int last = span(p, clipped(hi));
    count = last - first + 1;
    if (count > MAXFUN) {
      count = -1;
      return first;
    }
    if (p == 1) {    // the hats in closed form: the recursion's values, several times cheaper
      double t_hi = clipped(hi) * cells, t_lo = clipped(lo) * cells;    // the ends in cells, once
      for (int k = 0; k < count; k++) {
        int j = first + k;
        value[k] = (hat_integral(j, hi, t_hi) - hat_integral(j, lo, t_lo)) / (2.0 * h);
        slope[k] = (hat(t_hi - j) - hat(t_lo - j)) / (2.0 * h);
      }
      return first;
    }
    double ia[MAXFUN], ib[MAXFUN], va[MAXFUN], vb[MAXFUN];
    integrals_at(hi, first, count, ia);
    integrals_at(lo, first, count, ib);
    values_at(hi, first, count, va);
    values_at(lo, first, count, vb);
    for (int k = 0; k < count; k++) {
      value[k] = (ia[k] - ib[k]) / (2.0 * h);
      slope[k] = (va[k] - vb[k]) / (2.0 * h);
    }
    return first;
  }

  // the Greville point of function j, (t_{j+1} + ... + t_{j+p}) / p: its node's place in [0, 1]
  double greville(int j) const
  {
    double sum = 0.0;
    for (int k = 1; k <= degree; k++) sum += knot(degree, j + k);
    return sum / degree;
  }

  // int_0^1 B_j du, the face integrals' per-axis factor
  double integral(int j) const { return (knot(degree, j + degree + 1) - knot(degree, j)) / (degree + 1); }
};

}    // namespace LAMMPS_NS

#endif
