/*
  The belief tracker's per-period grid arithmetic (uwoc_mj/tracking/belief.py), in C on
  double arrays: the response at every grid node, the sample's likelihood, the posterior
  (prior times likelihood, normalised), the gain's Rao-Blackwellised update, and the
  moments; the gate's in-view sums, the light evidence's sums over a turn, and the re-zoom's
  matrices and the in-view table's cosines. belief.py's numpy methods (light_evidence.py's
  Python loop) are the reference (tests/test_belief_native.py holds the two together to
  1e-12, the matrices and tables bit for bit; tests/test_light_evidence.py the sums). Plain C99, no Python: belief_module.c makes them the extension
  uwoc_mj.tracking._belief (the arrays passed as buffers), uwoc_mj/tracking/belief_native.py
  loads it.

  The grid: n points per axis, weights W[i * n + j] (pan i, tilt j) with two axes, W[i] with
  one. Node (i, j) sits at b = centre + hu0[i], hu1[j] (deg); the detector looks
  off_a = base_a - hu_a off the transmitter on axis a, base_a = G_a - centre_a + psi_a.
*/
#include <math.h>
#include <stddef.h>

/* The layout the Python side checks (bump when an argument list changes). */
int uwoc_belief_layout(void) { return 6; }

/*
  A quadrant detector's term per node on one axis: off = base - hu[i], q = sign(off) h(|off|),
  h linearly interpolated in the table (theta[0 .. table_n - 1] evenly spaced from 0,
  values), its last value beyond; out[i] = (qpd - q)^2 (-0.5 / var_q). As numpy.interp.
*/
void uwoc_belief_qpd_terms(int n, double base, const double* hu, const double* theta,
                           const double* values, long table_n, double qpd, double var_q,
                           double* out) {
  const double per = (table_n - 1) / (theta[table_n - 1] - theta[0]);
  const double neg_half_over_var = -0.5 / var_q;
  for (int i = 0; i < n; i++) {
    const double off = base - hu[i];
    const double x = fabs(off);
    double h;
    if (x >= theta[table_n - 1]) {
      h = values[table_n - 1];
    } else {
      long j = (long)((x - theta[0]) * per);
      if (j > table_n - 2) j = table_n - 2;
      while (j > 0 && theta[j] > x) j--;
      while (j < table_n - 2 && theta[j + 1] <= x) j++;
      const double slope = (values[j + 1] - values[j]) / (theta[j + 1] - theta[j]);
      h = slope * (x - theta[j]) + values[j];
      if (isnan(h)) h = x == theta[j] ? values[j] : values[j + 1];
    }
    const double e = qpd - copysign(h, off);
    out[i] = (e * e) * neg_half_over_var;
  }
}

/* The moments of the weights w: out[0], out[1] the pan marginal's sums of hu0 and hu0^2,
   out[2], out[3] the tilt's (two axes), out[4] the sum of w * log_g (log_g NULL: 0). */
void uwoc_belief_moments(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, const double* log_g, double* out) {
  double m0 = 0.0, m02 = 0.0, m1 = 0.0, m12 = 0.0, wlg = 0.0;
  if (n_axes == 1) {
    for (int i = 0; i < n; i++) {
      m0 += w[i] * hu0[i];
      m02 += w[i] * (hu0[i] * hu0[i]);
      if (log_g) wlg += w[i] * log_g[i];
    }
  } else {
    /* One pass: each row's sum, and each column's summed over the rows in order (the same
       sums as a pass per column). */
    double col[n];
    for (int j = 0; j < n; j++) col[j] = 0.0;
    for (int i = 0; i < n; i++) {
      const double* row = w + (size_t)i * n;
      const double* lg = log_g ? log_g + (size_t)i * n : NULL;
      double r = 0.0;
      if (lg) {
        for (int j = 0; j < n; j++) {
          r += row[j];
          wlg += row[j] * lg[j];
          col[j] += row[j];
        }
      } else {
        for (int j = 0; j < n; j++) {
          r += row[j];
          col[j] += row[j];
        }
      }
      m0 += r * hu0[i];
      m02 += r * (hu0[i] * hu0[i]);
    }
    for (int j = 0; j < n; j++) {
      m1 += col[j] * hu1[j];
      m12 += col[j] * (hu1[j] * hu1[j]);
    }
  }
  out[0] = m0; out[1] = m02; out[2] = m1; out[3] = m12; out[4] = wlg;
}

/*
  One sample's update. Reads the prior weights w and the gain per node l; writes the
  posterior into post (normalised when its total is positive and finite) and log g per
  node into log_g, and into out[8]: out[0] the total of prior times likelihood (the caller
  keeps the prior when it is not positive and finite), out[1 .. 5] uwoc_belief_moments of
  the weights kept (post, or w when the total is not positive and finite) with log_g,
  out[6], out[7] the prior's sums of w e and w e^2, e = l + log g with the prior's l (the
  sample's normalised innovation, belief.py's _sample_nis; summed in node order).

  Per node, log g is the nearest entry of log_table[0 .. table_n - 1] (per_theta entries
  per deg) at the node's angle off the detector's axis, |off_0| or |off|.
  dark == 0, a lit sample: log_v = log V; init_l != 0 first sets l = log_v - log g (the
  first sample's own explanation); d = (log_v - l) - log g, ll = d^2 (-0.5 / s), plus the
  quadrant terms lq0[i] + lq1[j] when q_theta is not NULL (uwoc_belief_qpd_terms of each
  axis's base and qpd0, qpd1 with var_q, on the table q_theta, q_values of q_n entries,
  written into lq[0 .. n - 1] and, two axes, lq[n .. 2 n - 1]); likelihood exp(ll) +
  outlier; k != 0 then moves l by k d (k = P_L / s).
  dark != 0: log_v is the dark level log(V + 2 sigma_n), inv_sd = 1 / sqrt(spread), the
  likelihood ndtr((log_v - l - log g) inv_sd) + outlier; l unchanged.
*/
void uwoc_belief_update(int n_axes, int n, const double* log_table, long table_n,
                        double per_theta, double base0, double base1, const double* hu0,
                        const double* hu1, const double* w, double* l, double* post,
                        double* log_g, int dark, int init_l, double log_v, double s,
                        double inv_sd, const double* q_theta, const double* q_values,
                        long q_n, double qpd0, double qpd1, double var_q, double* lq,
                        double outlier, double k, double* out) {
  const int n1 = n_axes == 1 ? 1 : n;
  const double neg_half_over_s = -0.5 / s;
  /* Below this log-likelihood exp(ll) < outlier 2^-54: outlier + exp(ll) rounds to outlier
     exactly, and the exp is skipped (outlier 0: never). */
  const double negligible = outlier > 0.0 ? log(outlier) - 38.0 : -INFINITY;
  const double* lq0 = NULL;
  const double* lq1 = NULL;
  if (q_theta && !dark) {
    uwoc_belief_qpd_terms(n, base0, hu0, q_theta, q_values, q_n, qpd0, var_q, lq);
    lq0 = lq;
    if (n_axes != 1) {
      uwoc_belief_qpd_terms(n, base1, hu1, q_theta, q_values, q_n, qpd1, var_q, lq + n);
      lq1 = lq + n;
    }
  }
  const size_t size = (size_t)n * n1;
  /* Three passes, the arithmetic per node as in one (each sum in node order): log g; the
     log-likelihood (kept in post) with the innovation's sums and the gain's update; the
     likelihood and the posterior. No library call in the first two keeps their values in
     registers. */
  double sq1[n1];  /* the squared offsets on the tilt axis, once per column (two axes) */
  if (n_axes != 1) {
    for (int j = 0; j < n; j++) {
      const double o1 = base1 - hu1[j];
      sq1[j] = o1 * o1;
    }
  }
  for (int i = 0; i < n; i++) {
    const double o0 = base0 - hu0[i];
    double* lg = log_g + (size_t)i * n1;
    if (n_axes == 1) {
      long index = (long)(fabs(o0) * per_theta + 0.5);
      if (index > table_n - 1) index = table_n - 1;
      lg[0] = log_table[index];
    } else {
      const double sq0 = o0 * o0;
      for (int j = 0; j < n; j++) {
        long index = (long)(sqrt(sq0 + sq1[j]) * per_theta + 0.5);
        if (index > table_n - 1) index = table_n - 1;
        lg[j] = log_table[index];
      }
    }
  }
  double total = 0.0, we = 0.0, we2 = 0.0;
  if (dark) {
    for (size_t at = 0; at < size; at++) {
      const double z = ((log_v - l[at]) - log_g[at]) * inv_sd;
      post[at] = w[at] * (0.5 * erfc(-z * M_SQRT1_2) + outlier);
      total += post[at];
    }
  } else {
    for (int i = 0; i < n; i++) {
      const double q0 = lq0 ? lq0[i] : 0.0;
      const size_t row = (size_t)i * n1;
      for (int j = 0; j < n1; j++) {
        const size_t at = row + j;
        const double lg = log_g[at];
        const double e = l[at] + lg;
        we += w[at] * e;
        we2 += w[at] * (e * e);
        if (init_l) l[at] = log_v - lg;
        const double d = (log_v - l[at]) - lg;
        double ll = (d * d) * neg_half_over_s;
        if (lq0) ll = ll + (n_axes == 1 ? q0 : q0 + lq1[j]);
        post[at] = ll;
        if (k != 0.0) l[at] = l[at] + d * k;
      }
    }
    for (size_t at = 0; at < size; at++) {
      const double ll = post[at];
      post[at] = w[at] * (ll < negligible ? outlier : exp(ll) + outlier);
      total += post[at];
    }
  }
  const int kept = total > 0.0 && isfinite(total);
  if (kept) {
    const double scale = 1.0 / total;
    for (size_t at = 0; at < size; at++) post[at] *= scale;
  }
  out[0] = total;
  uwoc_belief_moments(n_axes, n, kept ? post : w, hu0, hu1, log_g, out + 1);
  out[6] = we;
  out[7] = we2;
}

/*
  The posterior's expected in-view fraction at two positions of the gimbal's axis: per axis
  the node (i, j) is off_a = base_a - hu_a off it (a0, a1 for the first position, b0, b1 for
  the second; the tilt's unread with one axis), r2 = |off|^2, and the node's fraction the
  table's nearest entry in r2, table[min((long)(r2 per2 + 0.5), table_n - 1)] (no square
  root). out[0], out[1] = the sums of w times the fraction.
*/
void uwoc_belief_in_view(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, double a0, double a1, double b0, double b1,
                         const double* table, long table_n, double per2, double* out) {
  const int n1 = n_axes == 1 ? 1 : n;
  double sa = 0.0, sb = 0.0;
  /* The squared offsets on the tilt axis at each position, once per column (two axes). */
  double qa2[n1], qb2[n1];
  if (n_axes != 1) {
    for (int j = 0; j < n; j++) {
      const double qa = a1 - hu1[j], qb = b1 - hu1[j];
      qa2[j] = qa * qa;
      qb2[j] = qb * qb;
    }
  }
  for (int i = 0; i < n; i++) {
    const double pa = a0 - hu0[i], pb = b0 - hu0[i];
    const double pa2 = pa * pa, pb2 = pb * pb;
    const double* wr = w + (size_t)i * n1;
    for (int j = 0; j < n1; j++) {
      double ra2 = pa2, rb2 = pb2;
      if (n_axes != 1) {
        ra2 = pa2 + qa2[j];
        rb2 = pb2 + qb2[j];
      }
      long ia = (long)(ra2 * per2 + 0.5), ib = (long)(rb2 * per2 + 0.5);
      if (ia > table_n - 1) ia = table_n - 1;
      if (ib > table_n - 1) ib = table_n - 1;
      sa += wr[j] * table[ia];
      sb += wr[j] * table[ib];
    }
  }
  out[0] = sa;
  out[1] = sb;
}

/*
  The light evidence's sums over the last turn of the scan (uwoc_mj/tracking/light_evidence.py,
  LightEvidence.fit): per sample k in order, j[k] its index less the mean index, l[k] its
  log V, p[k] and (two axes; q NULL with one) q[k] the scan angles (deg). out[12] = the sums
  of p, q, j p, j q, p^2, q^2, p q, p l, q l, l, j l, in that order, and the largest |p|,
  |q| (the q terms 0 with one axis); each sum in sample order, as light_evidence.py's
  Python loop (the reference) takes it.
*/
void uwoc_belief_turn_sums(int n, const double* j, const double* l, const double* p,
                           const double* q, double* out) {
  double sp = 0.0, sq = 0.0, tp = 0.0, tq = 0.0, spp = 0.0, sqq = 0.0, spq = 0.0;
  double spl = 0.0, sql = 0.0, sl = 0.0, tl = 0.0, reach = 0.0;
  for (int k = 0; k < n; k++) {
    const double jk = j[k], lk = l[k], pk = p[k];
    sp += pk;
    tp += jk * pk;
    spp += pk * pk;
    spl += pk * lk;
    sl += lk;
    tl += jk * lk;
    if (fabs(pk) > reach) reach = fabs(pk);
    if (q) {
      const double qk = q[k];
      sq += qk;
      tq += jk * qk;
      sqq += qk * qk;
      spq += pk * qk;
      sql += qk * lk;
      if (fabs(qk) > reach) reach = fabs(qk);
    }
  }
  out[0] = sp; out[1] = sq; out[2] = tp; out[3] = tq; out[4] = spp; out[5] = sqq;
  out[6] = spq; out[7] = spl; out[8] = sql; out[9] = sl; out[10] = tl; out[11] = reach;
}

/*
  The re-zoom's interpolation matrix (belief.py's _interpolation_matrix): m[i * n_old + k]
  with (m f_old)[i] f linearly interpolated at new[i] from the n_old evenly spaced nodes
  old0, old1, ... (0 outside them): f = (new - old0) (1 / (old1 - old0)), i0 = floor(f)
  within 0 .. n_old - 2, weights 1 - (f - i0) and f - i0, as the numpy reference rounds them.
*/
void uwoc_belief_interpolation(int n_new, const double* new_nodes, int n_old, double old0,
                               double old1, double* m) {
  const double per = 1.0 / (old1 - old0);
  for (size_t at = 0; at < (size_t)n_new * n_old; at++) m[at] = 0.0;
  for (int i = 0; i < n_new; i++) {
    const double f = (new_nodes[i] - old0) * per;
    if (!(f >= 0.0 && f <= n_old - 1)) continue;
    long i0 = (long)floor(f);
    if (i0 > n_old - 2) i0 = n_old - 2;
    if (i0 < 0) i0 = 0;
    const double frac = f - (double)i0;
    m[(size_t)i * n_old + i0] = 1.0 - frac;
    m[(size_t)i * n_old + i0 + 1] = frac;
  }
}

/*
  The diffusion's column-stochastic kernel (belief.py's _diffusion_matrix) from e[d] =
  exp(-d^2 / (2 v)) per index distance d: k[i * n + j] = e[|i - j|] over its column's sum
  (summed over i in order, as numpy's sum over the first axis).
*/
void uwoc_belief_kernel(int n, const double* e, double* k) {
  double sums[n];
  for (int j = 0; j < n; j++) sums[j] = 0.0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      const double v = e[i > j ? i - j : j - i];
      k[(size_t)i * n + j] = v;
      sums[j] += v;
    }
  for (int j = 0; j < n; j++) sums[j] = 1.0 / sums[j];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) k[(size_t)i * n + j] = k[(size_t)i * n + j] * sums[j];
}

/*
  The in-view table's cosines (belief.py's _in_view_table, a > 0): at r = sqrt(y), y evenly
  spaced over 0 .. (R + a)^2 in n points as numpy.linspace makes them (y_i = i step + 0, step
  = (R + a)^2 / (n - 1), the last (R + a)^2 itself), clipped to -1 .. 1. Two axes: out[i] =
  ((R^2 - r^2) - a^2) / ((2 r) a), out[0] = 1 if a < R else -1. One axis: out[i] = -(R + r)
  / a and out[n + i] = (R - r) / a. The arccos stays numpy's.
*/
void uwoc_belief_view_cosines(int n_axes, int n, double big_r, double a, double* out) {
  /* (R + a) ** 2 as Python takes it: libm's pow. */
  const double stop = pow(big_r + a, 2.0);
  const double step = stop / (double)(n - 1);
  const double rr = big_r * big_r, aa = a * a;
  for (int i = 0; i < n; i++) {
    const double y = i == n - 1 ? stop : (double)i * step + 0.0;
    const double r = sqrt(y);
    if (n_axes == 1) {
      double lo = -(big_r + r) / a, hi = (big_r - r) / a;
      out[i] = lo < -1.0 ? -1.0 : (lo > 1.0 ? 1.0 : lo);
      out[n + i] = hi < -1.0 ? -1.0 : (hi > 1.0 ? 1.0 : hi);
    } else {
      double c = i == 0 ? (a < big_r ? 1.0 : -1.0) : ((rr - r * r) - aa) / ((2.0 * r) * a);
      out[i] = c < -1.0 ? -1.0 : (c > 1.0 ? 1.0 : c);
    }
  }
}
