/*
  The channel's geometry (optics/channel.py, Channel.geometry's arithmetic before the optics'
  response and the line of sight): the same operations in the same order as the Python
  reference, so the numbers are its own bit for bit (tests/test_channel_native.py). Built
  with -ffp-contract=off (no fused multiply-adds). Python's math.atan2 and its float % are
  written out as CPython computes them; math.hypot is CPython's own (the caller passes it).

  lp, pp: the LED's and the photodiode's positions; lm, pm, bm, rm: the LED's, the
  photodiode's, the boresight's and the gimbal base's row-major rotation matrices. Writes
  the unit line to the LED into ray and (distance, cos theta, cos off-axis, pan, tilt, and
  the line's x and y in the photodiode's frame) into out, less the two hypot terms the caller
  supplies: uwoc_channel_geometry fills out[0..2], out[5..6] and the four atan2 arguments
  (b, l) = (bx, by, bz, lx, ly, lz) into bl; uwoc_channel_angles finishes pan and tilt.
  Returns 0, or 1 for a zero distance (Python divides by it and raises).

  The aperture's rays and the bubbles (Channel._aperture_clear's numpy, the same operations
  in the same order: numpy's einsum over three components sums them as (0 + 2) + 1):
  uwoc_aperture_rays writes the seven rays' starts, unit directions and lengths, and
  uwoc_aperture_unblocked counts the rays clear of geoms that no bubble blocks.

  The measurement after the geometry (Channel.measure's arithmetic after the geometry, the
  beam's, the path's and the chain's methods written out in their order): uwoc_channel_measure
  takes the bound constants c (UWOC_MEASURE_CONSTANTS, channel.py's Channel._bind_measure)
  and the period's inputs in (distance, cos theta, cos off-axis, fraction, clear, fading, unit
  noise), with a quadrant detector quad (its four shares, its four unit noises), and writes
  (v_d, signal, x1, theta, off-axis, power, loss, fading, qpd_pan, qpd_tilt) into out. The
  beam: beams.LambertianBeam (the paper's LED) or beams.GaussianBeam (gaussian.py's
  fraction_on_disc with scipy's chndtr, chndtr; the far tail below its _TAIL_SWITCH left to
  the Python). The chain: chains.PaperChain (R_sys or the detector's noise) or
  chains.PhysicalChain on one detector or a quadrant detector's four: its automatic gain's
  _settle and _set_gain, the sample, the ADC, on the gain's state g (physical_settle; the
  caller reads it from the chain and writes back what moved, and g[7]: saturated). Returns
  0, or 1 where Python would raise (a zero divisor, exp's or ** 's overflow, the square root of
  a negative variance, round of a non-finite value) or where the Python takes another path
  (the Gaussian tail): the caller then runs the reference, which raises or computes it.

  The data link's columns of a row (sim/end.py's link_values(*link_state(link, meas,
  in_view)) with optics/link.py's Link.judge without pointing jitter written out):
  uwoc_link_columns takes the link's constants c (UWOC_LINK_CONSTANTS, Link._columns_bound)
  and the period's power on the detector, line of sight, in view and clipped, and writes
  (link_up, link_state, rate_bps, ber, ber_met_fraction) into out; 1 where Python would
  raise (a zero divisor, the square root of a negative SNR). The data receiver's amplifier
  (Link._en_c_a2, its e_n C term, and Link.saturation_power_w, its rail) is Link.judge's and
  link_state's too: the rate the cubic's root where the e_n C term is not 0, the state 4
  (saturated) from the rail's power up.
*/
#include <float.h>
#include <math.h>
#include <Python.h>
#include "../py_math.h"

#define UWOC_CHANNEL_LAYOUT 6

/* scipy.special's chndtr(x, k, lambda) for doubles (cython_special's, the function its ufunc
   calls; its last argument is Cython's skip-dispatch flag). */
typedef double (*uwoc_chndtr_fn)(double, double, double, int);

int uwoc_channel_layout(void) { return UWOC_CHANNEL_LAYOUT; }


/* CPython's float % (Objects/floatobject.c, float_rem), for a non-zero wx. */
static double py_mod(double vx, double wx) {
  double mod = fmod(vx, wx);
  if (mod) {
    if ((wx < 0) != (mod < 0)) mod += wx;
  } else {
    mod = copysign(0.0, wx);
  }
  return mod;
}

int uwoc_channel_geometry(const double* lp, const double* pp, const double* lm,
                          const double* pm, const double* bm, const double* rm, double* ray,
                          double* out, double* bl) {
  const double vx = lp[0] - pp[0], vy = lp[1] - pp[1], vz = lp[2] - pp[2];
  const double dist = sqrt(vx * vx + vy * vy + vz * vz);
  if (dist == 0.0) return 1;
  const double ex = vx / dist, ey = vy / dist, ez = vz / dist;
  ray[0] = ex;
  ray[1] = ey;
  ray[2] = ez;
  out[0] = dist;
  out[1] = -(ex * lm[2] + ey * lm[5] + ez * lm[8]);
  out[2] = ex * pm[2] + ey * pm[5] + ez * pm[8];
  bl[3] = rm[0] * ex + rm[3] * ey + rm[6] * ez;
  bl[4] = rm[1] * ex + rm[4] * ey + rm[7] * ez;
  bl[5] = rm[2] * ex + rm[5] * ey + rm[8] * ez;
  bl[0] = rm[0] * bm[2] + rm[3] * bm[5] + rm[6] * bm[8];
  bl[1] = rm[1] * bm[2] + rm[4] * bm[5] + rm[7] * bm[8];
  bl[2] = rm[2] * bm[2] + rm[5] * bm[5] + rm[8] * bm[8];
  out[5] = ex * pm[0] + ey * pm[3] + ez * pm[6];
  out[6] = ex * pm[1] + ey * pm[4] + ez * pm[7];
  return 0;
}

/* pan and tilt into out[3], out[4] from bl and the hypots of (bx, by) and (lx, ly). */
void uwoc_channel_angles(const double* bl, double hypot_b, double hypot_l, double* out) {
  double pan = py_atan2(bl[1], bl[0]) - py_atan2(bl[4], bl[3]);
  pan = py_mod(pan + M_PI, 2.0 * M_PI) - M_PI;
  out[3] = pan;
  out[4] = py_atan2(bl[2], hypot_b) - py_atan2(bl[5], hypot_l);
}

/* CPython's round(x) of a float (Objects/floatobject.c, float___round___impl without
   ndigits): the nearest integer, halves to even. */
static double py_round(double x) {
  double rounded = round(x);
  if (fabs(x - rounded) == 0.5) rounded = 2.0 * round(x / 2.0);
  return rounded;
}

/* chains.PhysicalChain.read_quadrants after its gain has settled: the four channels'
   samples (p: x1, the four shares, the gain, the four unit noises, volts per watt, amps per
   watt, z, z^2, the current variance's constant and slope, the LSB, the full scale, the
   reported volts per ADC volt) into out: (their sum, qpd_pan, qpd_tilt, saturated).
   Returns 0, or 1 where Python raises (a non-finite value rounded, a negative variance). */
int uwoc_chain_quadrants(const double* p, double* out) {
  const double x1 = p[0], gain = p[5], vpw = p[10], amps = p[11], z = p[12], z2 = p[13];
  const double cst = p[14], slope = p[15], lsb = p[16], full = p[17], scale = p[18];
  const double top = full - lsb;
  double volts[4];
  int saturated = 0;
  for (int i = 0; i < 4; i++) {
    const double power = x1 * p[1 + i] * gain / vpw;
    const double positive = 0.0 > power ? 0.0 : power; /* max(power, 0.0) */
    const double variance = z2 * (cst + slope * positive);
    if (variance < 0.0) return 1;
    const double v = power * amps * z + sqrt(variance) * p[6 + i];
    const double q = v / lsb;
    if (!isfinite(q)) return 1;
    double code = (py_round(q) + 0.0) * lsb;
    code = -full > code ? -full : code; /* max(-full, code) */
    code = code < top ? code : top;     /* min(top, code) */
    saturated = saturated || code >= top || code <= -full;
    volts[i] = code;
  }
  for (int i = 0; i < 4; i++) volts[i] *= scale;
  const double total = volts[0] + volts[1] + volts[2] + volts[3];
  out[0] = total;
  out[3] = saturated;
  if (total <= 0.0) {
    out[1] = out[2] = Py_NAN;
    return 0;
  }
  const double pan = (volts[0] + volts[1] - volts[2] - volts[3]) / total;
  const double tilt = (volts[0] + volts[3] - volts[1] - volts[2]) / total;
  /* max(-1.0, min(1.0, v)) */
  const double pan_low = pan < 1.0 ? pan : 1.0, tilt_low = tilt < 1.0 ? tilt : 1.0;
  out[1] = pan_low > -1.0 ? pan_low : -1.0;
  out[2] = tilt_low > -1.0 ? tilt_low : -1.0;
  return 0;
}

/* chains.PhysicalChain.noise_variance at signal_v (p: volts per watt, the channels, z^2,
   the current variance's constant and slope, the quantisation's variance, the reported
   volts per ADC volt), its operations in its order: max(signal_v, 0) as its conditional
   (a nan stays nan), the share of each channel, their variances summed, scaled twice. */
double uwoc_chain_noise_variance(const double* p, double signal_v) {
  const double vpw = p[0], n = p[1], z2 = p[2], cst = p[3], slope = p[4], q2 = p[5];
  const double scale = p[6];
  const double power = (0.0 > signal_v ? 0.0 : signal_v) / vpw;
  const double share = power / n;
  const double channel = z2 * (cst + slope * share);
  const double adc = n * (channel + q2);
  return adc * scale * scale;
}

/* chains.PaperChain.noise_variance at signal_v with the detector's noise (p: volts per
   watt, the shot noise's factor per watt and hertz, the bandwidth, the background, dark and
   thermal variances, paper volts per amp), its operations in its order: max(signal_v, 0) as
   its conditional (a nan stays nan), the power, the four terms summed, scaled twice. The
   caller checks the volts per watt is not zero (Python's ZeroDivisionError). */
double uwoc_paper_noise_variance(const double* p, double signal_v) {
  const double power = (0.0 > signal_v ? 0.0 : signal_v) / p[0];
  const double var_i = p[1] * power * p[2] + p[3] + p[4] + p[5];
  return var_i * p[6] * p[6];
}

/* The seven aperture rays (7 x 3 starts and directions, 7 lengths): the central one from pp
   along ray over dist, then one from each ring point (ring: 6 x 2, in the photodiode's x, y
   plane, pm its row-major rotation) to the source's aperture: the LED at lp plus scale times
   the ring point's offset from pp (scale 0: the LED's point). */
void uwoc_aperture_rays(const double* pp, const double* pm, const double* lp,
                        const double* ray, double dist, const double* ring, double* starts,
                        double* dirs, double* lengths, double scale) {
  for (int j = 0; j < 3; j++) {
    starts[j] = pp[j];
    dirs[j] = ray[j];
  }
  lengths[0] = dist;
  for (int i = 1; i < 7; i++) {
    const double r0 = ring[2 * (i - 1)], r1 = ring[2 * (i - 1) + 1];
    double* s = starts + 3 * i;
    double to[3];
    for (int j = 0; j < 3; j++) {
      s[j] = (pp[j] + r0 * pm[3 * j]) + r1 * pm[3 * j + 1];
      to[j] = scale > 0.0 ? (lp[j] + scale * (s[j] - pp[j])) - s[j] : lp[j] - s[j];
    }
    const double length = sqrt((to[0] * to[0] + to[2] * to[2]) + to[1] * to[1]);
    lengths[i] = length;
    for (int j = 0; j < 3; j++) dirs[3 * i + j] = to[j] / length;
  }
}

/* Of the rays whose bit is set in clear (those clear of geoms), how many no sphere (centres
   n x 3, radii n) blocks. A sphere is first culled as Channel._near_beam does (farther than
   reach = the largest radius + ring_radius + 1e-9 from the central line from pp along ray,
   or beyond its ends); the rest are tested as bubbles.segments_hit_spheres does. */
int uwoc_aperture_unblocked(const double* starts, const double* dirs, const double* lengths,
                            int clear, const double* centres, const double* radii,
                            Py_ssize_t n, const double* pp, const double* ray, double dist,
                            double ring_radius) {
  int lit = clear & 0x7f, count = 0;
  for (int i = 0; i < 7; i++) count += (lit >> i) & 1;
  if (n == 0 || lit == 0) return count;
  double largest = radii[0];
  for (Py_ssize_t b = 1; b < n; b++)
    if (radii[b] > largest) largest = radii[b];
  const double reach = largest + ring_radius + 1e-9, half_dist = 0.5 * dist;
  int blocked = 0;
  for (Py_ssize_t b = 0; b < n && blocked != lit; b++) {
    const double* c = centres + 3 * b;
    const double w0 = c[0] - pp[0], w1 = c[1] - pp[1], w2 = c[2] - pp[2];
    const double t = (w0 * ray[0] + w2 * ray[2]) + w1 * ray[1];
    if (!((w0 * w0 + w2 * w2) + w1 * w1 - t * t <= reach * reach &&
          fabs(t - half_dist) <= half_dist + reach))
      continue;
    const double r2 = radii[b] * radii[b];
    for (int i = 0; i < 7; i++) {
      if (!((lit >> i) & 1) || ((blocked >> i) & 1)) continue;
      const double* o = starts + 3 * i;
      const double* u = dirs + 3 * i;
      const double v0 = c[0] - o[0], v1 = c[1] - o[1], v2 = c[2] - o[2];
      const double ti = (v0 * u[0] + v2 * u[2]) + v1 * u[1];
      const double miss2 = (v0 * v0 + v2 * v2) + v1 * v1 - ti * ti;
      if (!(miss2 <= r2)) continue;
      const double gap = r2 - miss2;
      const double half = sqrt(gap > 0.0 ? gap : 0.0);
      if (ti + half >= 0.0 && ti - half <= lengths[i]) blocked |= 1 << i;
    }
  }
  for (int i = 0; i < 7; i++) count -= (blocked >> i) & 1;
  return count;
}


/* Python's float ** (Objects/floatobject.c, float_pow) for a finite, non-zero exponent and
   a base that is not negative: a nan base returned as it is (its sign kept, where the C
   library's pow may return another nan), a base of 1 as 1, else the C library's pow, the
   exponent read through a volatile so that the call stays a call (py_square: a compiler
   folds pow(x, 2.0) into x * x, another last bit for about 1 x in 1000). */
static double py_pow(double base, double exponent) {
  if (isnan(base)) return base;
  if (base == 1.0) return 1.0;
  volatile double e = exponent;
  return pow(base, e);
}

/* -x as Python's unary minus computes it, before what it multiplies or divides: through a
   volatile, so that the compiler does not move the sign onto the product (-(a b) for (-a) b:
   the same for every number, another nan's sign for a nan operand). */
static double negated(double x) {
  volatile double v = -x;
  return v;
}

/* The paper LED's cos^m (beams.LambertianBeam.pattern). */
static double lambertian_pattern(double order, double cos_theta) {
  return cos_theta <= 0.0 ? 0.0 : py_pow(cos_theta, order);
}

/* Where Python's float ** raises for a positive base (float_pow's errno): an overflow, or a
   result below the normal range that is not zero (ERANGE kept). */
static int pow_raises(double result) {
  return isinf(result) || (result != 0.0 && fabs(result) < DBL_MIN);
}

/* The beam's effective pattern (collected) and the pattern the chain's gain is per unit of
   (pattern: the point pattern for the paper's chain, else collected) at this distance and
   emission angle: beams.LambertianBeam's or beams.GaussianBeam's (with gaussian.py's
   fraction_on_disc; chndtr: scipy.special's, the function its ufunc calls). 1 where Python
   would raise, or where the Gaussian fraction is below gaussian._TAIL_SWITCH (its Python
   integrates the tail). */
static int beam_patterns(const double* c, double dist, double cos_theta, uwoc_chndtr_fn chndtr,
                         double* collected, double* pattern) {
  const double radius = c[3], point = c[16];
  if (c[21] == 0.0) { /* LambertianBeam.effective_pattern, then pattern */
    const double order = c[0];
    if (dist == 0.0) return 1;
    const double t = radius / dist;
    if (t < 0.0) return 1; /* not met: a distance and a radius are not negative */
    const double t2 = py_pow(t, 2.0);
    const double k = 0.5 * (order + 1.0);
    const double kt2 = k * t2;
    if (kt2 == 0.0) return 1;
    const double grown = negated(k) * log1p(t2);
    const double shrunk = expm1(grown);
    if (isinf(shrunk) && isfinite(grown)) return 1; /* math.expm1's OverflowError */
    const double share = negated(shrunk) / kt2;
    const double base = lambertian_pattern(order, cos_theta);
    if (isfinite(cos_theta) && pow_raises(base)) return 1;
    *collected = base * share;
    *pattern = point != 0.0 ? lambertian_pattern(order, cos_theta) : *collected;
    return 0;
  }
  /* GaussianBeam.effective_pattern: beam_radius_m and fraction_on_disc written out */
  const double tan_div = c[22], tan2_div = c[23], w0_2 = c[24], jitter2 = c[25];
  double got = 0.0;
  if (!(cos_theta <= 0.0)) {
    const double a = radius, d = dist;
    const double across = 1.0 - cos_theta * cos_theta;
    const double s = d * sqrt(across > 0.0 ? across : 0.0); /* max(0.0, across) */
    const double spread = d * cos_theta * tan_div;
    const double w2 = w0_2 + spread * spread + jitter2 * d * d;
    if (w2 < 0.0) return 1; /* math.sqrt's ValueError */
    const double w = sqrt(w2);
    double f = 0.0;
    if (a != 0.0) {
      if (w == 0.0) return 1;
      const double u = 2.0 * s / w, v = 2.0 * a / w;
      if (u == 0.0) {
        f = negated(expm1(-0.5 * v * v));
      } else {
        if (chndtr == NULL) return 1;
        f = chndtr(v * v, 2.0, u * u, 0);
        if (!(f >= 1e-30)) return 1; /* gaussian._TAIL_SWITCH: the tail's quadrature */
        f = f < 1.0 ? f : 1.0;
      }
    }
    const double denominator = 2.0 * a * a;
    if (denominator == 0.0) return 1;
    got = f * d * d * tan2_div / denominator;
  }
  *collected = got;
  if (point == 0.0) {
    *pattern = got;
  } else if (cos_theta <= 0.0) { /* GaussianBeam.pattern */
    *pattern = 0.0;
  } else {
    const double c2 = cos_theta * cos_theta;
    if (c2 == 0.0 || tan2_div == 0.0) return 1;
    const double tan2 = (1.0 - c2) / c2;
    const double exponent = -2.0 * tan2 / tan2_div;
    const double value = exp(exponent);
    if (isinf(value) && isfinite(exponent)) return 1; /* math.exp's OverflowError */
    *pattern = value;
  }
  return 0;
}

/* PhysicalChain._settle, and _set_gain where it moves the gain, on the gain's state g (in:
   gain_v_a, _scale, _z2, _i_var_const, _hold_level_v; out: the same, then _floor_v and
   whether the gain was set). 1 where Python would raise. */
static int physical_settle(const double* c, double power, double* g) {
  g[6] = 0.0;
  if (c[27] == 0.0) return 0; /* a fixed gain */
  const double amps = c[28], full = c[29], settled = c[30], target = c[31], lo = c[32];
  const double hi = c[33], shot = c[35], thermal_z1 = c[36], slope = c[37];
  const double quantisation = c[38], channels = c[39], z_ref = c[40], hold_sigmas = c[41];
  const double level = power * amps * g[0];
  if (!(level >= g[4])) return 0; /* no carrier: hold */
  if (level == 0.0) return 1;
  const double base = target * full / level;
  double z;
  if (base == 0.0) {
    z = g[0] * py_pow(base, settled);
  } else {
    if (base < 0.0) return 1; /* not met: a level at or above the hold is positive */
    const double raised = py_pow(base, settled);
    if (isfinite(base) && pow_raises(raised)) return 1;
    z = g[0] * raised;
  }
  z = z > lo ? z : lo; /* max(lo, z) */
  z = z < hi ? z : hi; /* min(hi, z) */
  if (z == 0.0) return 1;
  /* _set_gain(z) */
  const double scale = z_ref / z, z2 = z * z, cst = shot + thermal_z1 / z;
  const double at_zero = z2 * (cst + slope * 0.0) + quantisation;
  if (at_zero < 0.0) return 1;
  const double floor2 = channels * at_zero * scale * scale;
  if (floor2 < 0.0) return 1;
  g[0] = z;
  g[1] = scale;
  g[2] = z2;
  g[3] = cst;
  g[4] = hold_sigmas * sqrt(at_zero);
  g[5] = sqrt(floor2);
  g[6] = 1.0;
  return 0;
}

int uwoc_channel_measure(const double* c, const double* in, const double* quad,
                         uwoc_chndtr_fn chndtr, double* g, double* out) {
  const double attenuation = c[1], gain = c[2];
  const double fraction_per_unit = c[4], watts_per_unit = c[5], rho_aligned = c[6];
  const double noise_std = c[7], detector = c[8], volts_per_watt = c[9];
  const double shot = c[10], bandwidth = c[11], background = c[12], dark = c[13];
  const double thermal = c[14], volts_per_amp = c[15], cap_ratio = c[17];
  const double cap_db = c[18], chain = c[26];
  const double dist = in[0], cos_theta = in[1], cos_off = in[2], fraction = in[3];
  const double clear = in[4], unit_noise = in[6];
  double fading = in[5];
  double collected, pattern;
  if (beam_patterns(c, dist, cos_theta, chndtr, &collected, &pattern)) return 1;
  const double exponent = negated(attenuation) * dist;
  const double path = exp(exponent);
  if (isinf(path) && isfinite(exponent)) return 1; /* math.exp's OverflowError */
  const double d2 = dist * dist;
  if (d2 == 0.0) return 1;
  const double unit = collected * path / d2;
  const double x1 = gain * pattern * path / d2;
  if (fading > 1.0) {
    double most = INFINITY;
    if (collected > 0.0) {
      const double denominator = collected * fraction_per_unit;
      if (denominator == 0.0) return 1;
      most = d2 / denominator;
    }
    if (fading > most) fading = most;
  }
  const double signal = x1 * fraction * clear * fading;
  const double power = watts_per_unit * unit * fraction * clear * fading;
  if (rho_aligned == 0.0) return 1;
  const double ratio = fraction / rho_aligned;
  const double loss = ratio > cap_ratio ? -10.0 * log10(ratio) : cap_db;
  out[8] = out[9] = Py_NAN;
  if (chain == 0.0) { /* PaperChain.read and noise_variance */
    double std = noise_std;
    if (detector != 0.0) {
      if (volts_per_watt == 0.0) return 1;
      const double p[7] = {volts_per_watt, shot, bandwidth, background, dark, thermal,
                           volts_per_amp};
      const double variance = uwoc_paper_noise_variance(p, signal);
      if (variance < 0.0) return 1; /* math.sqrt's ValueError */
      std = sqrt(variance);
    }
    out[0] = signal + std * unit_noise;
    g[7] = c[19];
  } else if (chain == 1.0) { /* PhysicalChain.read: _settle, _sample, digitise, _clipped */
    if (physical_settle(c, power, g)) return 1;
    const double amps = c[28], full = c[29], lsb = c[34], slope = c[37];
    const double volts = power * amps * g[0];
    const double positive = 0.0 > power ? 0.0 : power; /* max(power, 0.0) */
    const double variance = g[2] * (g[3] + slope * positive);
    if (variance < 0.0) return 1; /* math.sqrt's ValueError */
    const double q = (volts + sqrt(variance) * unit_noise) / lsb;
    if (!isfinite(q)) return 1; /* round's ValueError or OverflowError */
    const double code = (py_round(q) + 0.0) * lsb;
    const double top = full - lsb, low = -full;
    const double high = code > low ? code : low; /* max(-full, code) */
    const double adc = high < top ? high : top;  /* min(full - lsb, ...) */
    g[7] = adc >= full - lsb || adc <= -full;
    out[0] = adc * g[1];
  } else { /* PhysicalChain.read_quadrants: _settle on the largest share, then the four */
    const double vpw = c[42];
    if (vpw == 0.0) return 1;
    const double quadrant_gain = clear * fading;
    double largest = quad[0]; /* max(shares[0], ..., shares[3]) */
    for (int i = 1; i < 4; i++)
      if (quad[i] > largest) largest = quad[i];
    if (physical_settle(c, x1 * largest * quadrant_gain / vpw, g)) return 1;
    double p[19] = {x1, quad[0], quad[1], quad[2], quad[3], quadrant_gain, quad[4], quad[5],
                    quad[6], quad[7], vpw, c[28], g[0], g[2], g[3], c[37], c[34], c[29], g[1]};
    double four[4];
    if (uwoc_chain_quadrants(p, four)) return 1;
    out[0] = four[0];
    out[8] = four[1];
    out[9] = four[2];
    g[7] = four[3];
  }
  out[1] = signal;
  out[2] = x1;
  const double ct = cos_theta < 1.0 ? cos_theta : 1.0;
  const double co = cos_off < 1.0 ? cos_off : 1.0;
  out[3] = acos(ct > -1.0 ? ct : -1.0);
  out[4] = acos(co > -1.0 ? co : -1.0);
  out[5] = power;
  out[6] = loss;
  out[7] = fading;
  return 0;
}

int uwoc_link_columns(const double* c, double power, int los, int in_view, int saturated,
                      double* out) {
  const double amps_per_watt = c[0], var0 = c[1], var_per_watt = c[2], required = c[3];
  const double bit_rate = c[4], cap = c[5], rate_fits = c[6];
  const double en_c = c[10], saturation_power = c[11];
  if (!los) { /* DARK: Verdict(0.0, 0.5, 0.0, False, 0.0) */
    out[0] = 0.0;
    out[1] = 1.0;
    out[2] = c[9];
    out[3] = c[7];
    out[4] = c[8];
    return 0;
  }
  const double current = amps_per_watt * power;
  const double noise = var0 + var_per_watt * power;
  if (noise == 0.0 || required == 0.0) return 1;
  const double snr = current * current / noise;
  const double eighth = snr * 0.125;
  if (eighth < 0.0) return 1; /* math.sqrt's ValueError */
  const double ber = 0.5 * erfc(sqrt(eighth));
  const int meets = snr >= required && rate_fits != 0.0;
  double rate = bit_rate * snr / required;
  if (en_c != 0.0) { /* Link._en_c_rate's operations in its order */
    const double root = (noise - en_c) / en_c / 3.0;
    if (root < 0.0) return 1; /* math.sqrt's ValueError */
    const double a = sqrt(root);
    const double q = current * current / (required * en_c);
    const double a3 = 2.0 * a * a * a;
    if (a3 == 0.0) return 1;
    rate = bit_rate * (2.0 * a * sinh(asinh(q / a3) / 3.0));
  }
  double state = 0.0;
  if (!in_view) {
    state = 2.0;
  } else if (saturated || power >= saturation_power) {
    state = 4.0;
  } else if (rate_fits == 0.0) {
    state = 5.0;
  } else if (!meets) {
    state = 3.0;
  }
  out[0] = state == 0.0 ? 1.0 : 0.0;
  out[1] = state;
  out[2] = state == 2.0 || state == 4.0 ? 0.0 : rate < cap ? rate : cap;
  out[3] = ber;
  out[4] = meets ? 1.0 : 0.0;
  return 0;
}
