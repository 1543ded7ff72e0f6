/*
  The lens and quadrant receivers' responses (uwoc_mj/optics/receivers.py) in plain C (no
  Python): uwoc_mj/optics/receivers_module.c wraps them as the module uwoc_mj.optics._receivers.

  The same operations in the same order as receivers.py's Python, which stays as the reference
  (the tests hold these to it bit for bit): the circle-circle overlap of a blur spot of radius
  a on a disc detector of radius r, the half difference D(s) = (2 / pi)(asin t + t sqrt(1 - t^2))
  of a whole spot, and the count of a spot's sunflower sample points on either side of a split
  line when the spot overlaps the detector's edge (the sample points come from receivers.py).
  Python's min(1.0, x) and max(-1.0, x) are written as the comparisons Python makes, so a nan
  goes where it goes there. No fused multiply-adds (setup.py: -ffp-contract=off).
*/
#include <math.h>

/* The argument layout of these functions: receivers_native.py checks it. */
int uwoc_receivers_layout(void) { return 2; }

static double clip1(double x) {
  const double v = (x < 1.0) ? x : 1.0;
  return (v > -1.0) ? v : -1.0;
}

double uwoc_disc_overlap(double offset, double a, double r) {
  const double s = fabs(offset);
  if (s >= a + r) return 0.0;
  if (s <= fabs(r - a)) return a <= r ? 1.0 : (r * r) / (a * a);
  const double alpha = acos(clip1((s * s + a * a - r * r) / (2.0 * s * a)));
  const double beta = acos(clip1((s * s + r * r - a * a) / (2.0 * s * r)));
  const double p = (-s + a + r) * (s + a - r) * (s - a + r) * (s + a + r);
  const double kite = 0.5 * sqrt(p > 0.0 ? p : 0.0);
  return (a * a * alpha + r * r * beta - kite) / (M_PI * a * a);
}

double uwoc_half_difference(double offset, double a) {
  const double t = clip1(offset / a);
  return (2.0 / M_PI) * (asin(t) + t * sqrt(1.0 - t * t));
}

/* The split differences (d_pan, d_tilt) of a spot centred (cx, cy), `offset` from the
   detector's centre: exact for a whole spot, else counted on the n sample points (x, y
   interleaved, of the unit disc). */
void uwoc_quadrant_split(double a, double r, double cx, double cy, double offset, int n,
                         const double* unit, double* d_pan, double* d_tilt) {
  if (offset + a <= r) {
    *d_pan = uwoc_half_difference(cy, a);
    *d_tilt = -uwoc_half_difference(cx, a);
    return;
  }
  const double rr = r * r;
  double sx = 0.0, sy = 0.0;
  long on = 0;
  for (int i = 0; i < n; i++) {
    const double px = unit[2 * i] * a + cx, py = unit[2 * i + 1] * a + cy;
    if (px * px + py * py <= rr) {
      on++;
      sx += (px > 0.0) - (px < 0.0);
      sy += (py > 0.0) - (py < 0.0);
    }
  }
  if (on == 0) { /* a sliver under one sample point's share: the nearest edge point's signs */
    *d_pan = (double)((cy > 0.0) - (cy < 0.0));
    *d_tilt = -(double)((cx > 0.0) - (cx < 0.0));
    return;
  }
  const double n_on = (double)on;
  *d_pan = sy / n_on;
  *d_tilt = -sx / n_on;
}

/* rho of a lens or quadrant receiver at theta_deg off axis in the site's y-z plane, over
   `aligned` (rho(0)): respond(0, sin t, cos t).fraction / aligned. The spot's x is -0.0, so
   its offset is |y| exactly (what math.hypot gives). */
double uwoc_lens_cut(double f, double a, double r, double aligned, double theta_deg) {
  const double t = theta_deg * (M_PI / 180.0);
  const double vy = sin(t), vz = cos(t);
  if (vz <= 0.0) return 0.0 / aligned;
  const double cy = -f * vy / vz;
  return vz * uwoc_disc_overlap(fabs(cy), a, r) / aligned;
}

/* qpd_pan of a quadrant receiver at a pan error e_rad: respond(0, -sin e, cos e).qpd_pan. */
double uwoc_qpd_cut(double f, double a, double r, int n, const double* unit, double e_rad) {
  const double vy = -sin(e_rad), vz = cos(e_rad);
  if (vz <= 0.0) return NAN;
  const double cx = -f * 0.0 / vz, cy = -f * vy / vz;
  const double offset = fabs(cy);
  const double rho = vz * uwoc_disc_overlap(offset, a, r);
  if (rho <= 0.0) return NAN;
  double d_pan, d_tilt;
  uwoc_quadrant_split(a, r, cx, cy, offset, n, unit, &d_pan, &d_tilt);
  return d_pan;
}

/* The central difference (f(x + h) - f(x - h)) / (2 h) of the two cuts, as
   uwoc_mj/sim/pointing.py takes their slopes. */
double uwoc_lens_cut_slope(double f, double a, double r, double aligned, double h,
                           double theta_deg) {
  return (uwoc_lens_cut(f, a, r, aligned, theta_deg + h)
          - uwoc_lens_cut(f, a, r, aligned, theta_deg - h)) / (2 * h);
}

double uwoc_qpd_cut_slope(double f, double a, double r, int n, const double* unit, double h,
                          double e_rad) {
  return (uwoc_qpd_cut(f, a, r, n, unit, e_rad + h)
          - uwoc_qpd_cut(f, a, r, n, unit, e_rad - h)) / (2 * h);
}
