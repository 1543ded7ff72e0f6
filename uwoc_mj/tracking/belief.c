/*
  The belief tracker's per-period grid arithmetic (uwoc_mj/tracking/belief.py), in C on
  double arrays: the response at every grid node, the sample's likelihood, the posterior
  (prior times likelihood, normalised), the gain's Rao-Blackwellised update, and the
  moments, and the sample's surprise under the prior's predictive mixture (its CDF, with
  scipy's ndtr and ndtri written out); the diffusion's products (numpy's dot's summation
  order); the gate's in-view sums, the light evidence's sums
  over a turn, and the re-zoom's matrices and the in-view table; the hot passes also four
  nodes at a time (the vector kernels below, the scalar code's bits; the C library's exp among
  them four lanes at a time, its bits). belief.py's numpy methods (light_evidence.py's
  Python loop) are the reference (tests/test_belief_native.py holds the two together to
  1e-12, the matrices and tables bit for bit; tests/test_light_evidence.py the sums). Plain
  C99, no Python: belief.h declares the functions belief_module.c calls (both include it),
  belief_module.c makes them the extension uwoc_mj.tracking._belief (the arrays passed as
  buffers), uwoc_mj/tracking/belief_native.py loads it.

  The grid: n points per axis, weights W[i * n + j] (pan i, tilt j) with two axes, W[i] with
  one. Node (i, j) sits at b = centre + hu0[i], hu1[j] (deg); the detector looks
  off_a = base_a - hu_a off the transmitter on axis a, base_a = G_a - centre_a + psi_a.
*/
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "belief.h"

/* The layout the Python side checks (bump when an argument list changes). */
int uwoc_belief_layout(void) { return 17; }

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

/*
  The standard normal CDF and its inverse as scipy.special.ndtr and ndtri compute them: Cephes'
  ndtr, erf, erfc and ndtri (Moshier, Cephes Math Library 2.x, as scipy's xsf/cephes/ndtr.h
  and ndtri.h carry them), the same coefficients, the same Horner order and the same libm
  exp, log and sqrt, so the same bits (tests/test_belief_native.py holds them to scipy's).
*/
static inline double polevl(double x, const double* coef, int n) {
  double ans = coef[0];
  for (int i = 1; i <= n; i++) ans = ans * x + coef[i];
  return ans;
}

/* polevl with a leading coefficient 1 left out of coef (n entries). */
static inline double p1evl(double x, const double* coef, int n) {
  double ans = x + coef[0];
  for (int i = 1; i < n; i++) ans = ans * x + coef[i];
  return ans;
}

static const double NDTR_P[] = {2.46196981473530512524E-10, 5.64189564831068821977E-1,
                                7.46321056442269912687E0, 4.86371970985681366614E1,
                                1.96520832956077098242E2, 5.26445194995477358631E2,
                                9.34528527171957607540E2, 1.02755188689515710272E3,
                                5.57535335369399327526E2};
static const double NDTR_Q[] = {1.32281951154744992508E1, 8.67072140885989742329E1,
                                3.54937778887819891062E2, 9.75708501743205489753E2,
                                1.82390916687909736289E3, 2.24633760818710981792E3,
                                1.65666309194161350182E3, 5.57535340817727675546E2};
static const double NDTR_R[] = {5.64189583547755073984E-1, 1.27536670759978104416E0,
                                5.01905042251180477414E0, 6.16021097993053585195E0,
                                7.40974269950448939160E0, 2.97886665372100240670E0};
static const double NDTR_S[] = {2.26052863220117276590E0, 9.39603524938001434673E0,
                                1.20489539808096656605E1, 1.70814450747565897222E1,
                                9.60896809063285878198E0, 3.36907645100081516050E0};
static const double NDTR_T[] = {9.60497373987051638749E0, 9.00260197203842689217E1,
                                2.23200534594684319226E3, 7.00332514112805075473E3,
                                5.55923013010394962768E4};
static const double NDTR_U[] = {3.35617141647503099647E1, 5.21357949780152679795E2,
                                4.59432382970980127987E3, 2.26290000613890934246E4,
                                4.92673942608635921086E4};
/* Cephes' MAXLOG, log(DBL_MAX). */
static const double CEPHES_MAXLOG = 7.09782712893383996843E2;

/* erf for 0 <= x <= 1 (ndtr asks no more of it; erf(-x) = -erf(x)). */
static inline double cephes_erf_small(double x) {
  const double z = x * x;
  return x * polevl(z, NDTR_T, 4) / p1evl(z, NDTR_U, 5);
}

/* erfc for a >= 1 (ndtr's use): 0 where it underflows. */
static inline double cephes_erfc_large(double a) {
  const double z = -a * a;
  if (z < -CEPHES_MAXLOG) return 0.0;
  const double e = exp(z);
  double p, q;
  if (a < 8.0) {
    p = polevl(a, NDTR_P, 8);
    q = p1evl(a, NDTR_Q, 8);
  } else {
    p = polevl(a, NDTR_R, 5);
    q = p1evl(a, NDTR_S, 6);
  }
  return (e * p) / q;
}

static inline double ndtr_inline(double a) {
  if (isnan(a)) return a;
  const double x = a * M_SQRT1_2;
  const double z = fabs(x);
  if (z < 1.0) return 0.5 + 0.5 * (x < 0.0 ? -cephes_erf_small(-x) : cephes_erf_small(x));
  const double y = 0.5 * cephes_erfc_large(z);
  return x > 0 ? 1.0 - y : y;
}

double uwoc_belief_ndtr(double a) { return ndtr_inline(a); }

static const double NDTRI_P0[] = {-5.99633501014107895267E1, 9.80010754185999661536E1,
                                  -5.66762857469070293439E1, 1.39312609387279679503E1,
                                  -1.23916583867381258016E0};
static const double NDTRI_Q0[] = {1.95448858338141759834E0, 4.67627912898881538453E0,
                                  8.63602421390890590575E1, -2.25462687854119370527E2,
                                  2.00260212380060660359E2, -8.20372256168333339912E1,
                                  1.59056225126211695515E1, -1.18331621121330003142E0};
static const double NDTRI_P1[] = {4.05544892305962419923E0, 3.15251094599893866154E1,
                                  5.71628192246421288162E1, 4.40805073893200834700E1,
                                  1.46849561928858024014E1, 2.18663306850790267539E0,
                                  -1.40256079171354495875E-1, -3.50424626827848203418E-2,
                                  -8.57456785154685413611E-4};
static const double NDTRI_Q1[] = {1.57799883256466749731E1, 4.53907635128879210584E1,
                                  4.13172038254672030440E1, 1.50425385692907503408E1,
                                  2.50464946208309415979E0, -1.42182922854787788574E-1,
                                  -3.80806407691578277194E-2, -9.33259480895457427372E-4};
static const double NDTRI_P2[] = {3.23774891776946035970E0, 6.91522889068984211695E0,
                                  3.93881025292474443415E0, 1.33303460815807542389E0,
                                  2.01485389549179081538E-1, 1.23716634817820021358E-2,
                                  3.01581553508235416007E-4, 2.65806974686737550832E-6,
                                  6.23974539184983293730E-9};
static const double NDTRI_Q2[] = {6.02427039364742014255E0, 3.67983563856160859403E0,
                                  1.37702099489081330271E0, 2.16236993594496635890E-1,
                                  1.34204006088543189037E-2, 3.28014464682127739104E-4,
                                  2.89247864745380683936E-6, 6.79019408009981274425E-9};

double uwoc_belief_ndtri(double y0) {
  if (y0 == 0.0) return -INFINITY;
  if (y0 == 1.0) return INFINITY;
  if (!(y0 >= 0.0 && y0 <= 1.0)) return NAN;
  int code = 1;
  double y = y0;
  if (y > (1.0 - 0.13533528323661269189)) { /* exp(-2) */
    y = 1.0 - y;
    code = 0;
  }
  if (y > 0.13533528323661269189) {
    y = y - 0.5;
    const double y2 = y * y;
    return (y + y * (y2 * polevl(y2, NDTRI_P0, 4) / p1evl(y2, NDTRI_Q0, 8)))
           * 2.50662827463100050242E0;
  }
  double x = sqrt(-2.0 * log(y));
  const double x0 = x - log(x) / x;
  const double z = 1.0 / x;
  double x1;
  if (x < 8.0) x1 = z * polevl(z, NDTRI_P1, 8) / p1evl(z, NDTRI_Q1, 8);
  else x1 = z * polevl(z, NDTRI_P2, 8) / p1evl(z, NDTRI_Q2, 8);
  x = x0 - x1;
  return code != 0 ? -x : x;
}

/*
  sum w[k] f(z[k]) over k < n, added as OpenBLAS's ddot (numpy's vdot of w and f(z)) adds on
  its Haswell-class kernel: blocks of 16 into 16 fused multiply-add accumulators (acc[k mod
  16]), reduced ((a0 + a2) + (a4 + a6)) + ((a8 + a10) + (a12 + a14)) plus the odd lanes'
  likewise, then the n mod 16 left over added in order, unfused. cdf_sum: f = ndtr, 1 exactly
  from z = 8.29 up and 0 below -37.7 (its underflow): those are not computed; dot_sum: f(z) =
  z (vdot itself). The fused multiply-add is the processor's where it has one (the function
  compiled for it, chosen once), else libm's (the same result, slower).
*/
#define CDF_OF(zk) ((zk) > 8.5 ? 1.0 : ((zk) < -40.0 ? 0.0 : ndtr_inline(zk)))
#define SAME_OF(zk) (zk)
#define BLAS_DOT_BODY(FMA, F)                                                      \
  double acc[16] = {0.0};                                                          \
  const long blocked = n & ~15L;                                                   \
  for (long k = 0; k < blocked; k++) {                                             \
    const double zk = z[k];                                                        \
    acc[k & 15] = FMA(w[k], F(zk), acc[k & 15]);                                   \
  }                                                                                \
  const double even = ((acc[0] + acc[2]) + (acc[4] + acc[6]))                      \
                      + ((acc[8] + acc[10]) + (acc[12] + acc[14]));                \
  const double odd = ((acc[1] + acc[3]) + (acc[5] + acc[7]))                       \
                     + ((acc[9] + acc[11]) + (acc[13] + acc[15]));                 \
  double dot = even + odd;                                                         \
  for (long k = blocked; k < n; k++) {                                             \
    const double zk = z[k];                                                        \
    dot += F(zk) * w[k];                                                           \
  }                                                                                \
  return dot;

static double cdf_sum_libm(long n, const double* w, const double* z) {
  BLAS_DOT_BODY(fma, CDF_OF)
}
static double dot_sum_libm(long n, const double* w, const double* z) {
  BLAS_DOT_BODY(fma, SAME_OF)
}

#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((target("fma"))) static double cdf_sum_fma(long n, const double* w,
                                                          const double* z) {
  BLAS_DOT_BODY(__builtin_fma, CDF_OF)
}
__attribute__((target("fma"))) static double dot_sum_fma(long n, const double* w,
                                                          const double* z) {
  BLAS_DOT_BODY(__builtin_fma, SAME_OF)
}

static int has_fma(void) {
  static int has = -1;
  if (has < 0) has = __builtin_cpu_supports("fma") ? 1 : 0;
  return has;
}

static double cdf_sum(long n, const double* w, const double* z) {
  return has_fma() ? cdf_sum_fma(n, w, z) : cdf_sum_libm(n, w, z);
}
static double dot_sum(long n, const double* w, const double* z) {
  return has_fma() ? dot_sum_fma(n, w, z) : dot_sum_libm(n, w, z);
}
#else
static double cdf_sum(long n, const double* w, const double* z) {
  return cdf_sum_libm(n, w, z);
}
static double dot_sum(long n, const double* w, const double* z) {
  return dot_sum_libm(n, w, z);
}
#endif

/*
  The vector kernels: the update's first two passes, the predictive CDF's and the mean
  gain's sums, the diffusion's kernel and the widening table four nodes at a time in
  256-bit registers (AVX2 with its fused multiply-add, compiled for it and chosen once
  where the processor has both). Each lane takes the scalar code's operations in its order,
  each rounded as there (add, subtract, multiply, divide and square root are exact IEEE
  operations in either form; no contraction, setup.py's flags), libm's exp (or exp_v, its
  bits) per lane where the scalar code calls it, and every sum that runs over the nodes in node order is still
  added one node at a time in that order: the same bits as the scalar code, which stays the
  reference and the path elsewhere (uwoc_belief_vector(0) selects it, for the tests). A
  pass that is such a sum and little else (the gate's fractions) is as fast in scalar code
  (the chain of additions is its time: four at a time with gathers it was slower on an AMD
  Zen 5), so it stays scalar; the posterior's pass, whose time was its exp per node, is four
  at a time with exp_v, and the moments are taken in the normalisation's pass.
*/
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define VECTOR_TARGET __attribute__((target("avx2,fma")))
#define HAS_VECTOR 1
#else
#define HAS_VECTOR 0
#endif

#if HAS_VECTOR
static int vector_state = -1;
#endif

/* Whether the vector kernels run: on < 0 asks, 0 or 1 sets (1 only where the processor has
   AVX2 and FMA). Returns the state in force after the call. */
int uwoc_belief_vector(int on) {
#if HAS_VECTOR
  if (vector_state < 0)
    vector_state = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 1 : 0;
  if (on >= 0)
    vector_state = on && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return vector_state;
#else
  (void)on;
  return 0;
#endif
}

#if HAS_VECTOR
/* polevl and p1evl over four lanes (the same Horner steps). */
VECTOR_TARGET static inline __m256d polevl_v(__m256d x, const double* coef, int n) {
  __m256d ans = _mm256_set1_pd(coef[0]);
#pragma GCC unroll 8
  for (int i = 1; i <= n; i++)
    ans = _mm256_add_pd(_mm256_mul_pd(ans, x), _mm256_set1_pd(coef[i]));
  return ans;
}

VECTOR_TARGET static inline __m256d p1evl_v(__m256d x, const double* coef, int n) {
  __m256d ans = _mm256_add_pd(x, _mm256_set1_pd(coef[0]));
#pragma GCC unroll 8
  for (int i = 1; i < n; i++)
    ans = _mm256_add_pd(_mm256_mul_pd(ans, x), _mm256_set1_pd(coef[i]));
  return ans;
}

/*
  The C library's exp over four lanes, its bits: glibc's exp (2.28 on, from Arm's optimized
  routines: sysdeps/ieee754/dbl-64/e_exp.c, EXP_TABLE_BITS 7) as its FMA variant
  (__exp_fma, which the library's ifunc picks on a processor with FMA and AVX2) computes it
  on its main path, |x| in [2^-54, 512): kd = fma(x, N / ln 2, shift), ki its bits, kd -=
  shift, r = fma(kd, -ln 2 / N lo, fma(kd, -ln 2 / N hi, x)), then with the table's tail and
  scale for ki mod N, tmp = fma(r^2 r^2, fma(r, C5, C4), fma(fma(r, C3, C2), r^2, r + tail)),
  exp = fma(scale, tmp, scale): each operation the one the library's machine code takes (read
  from this machine's libm.so.6, Debian's glibc 2.36), on the same constants and table
  (__exp_data: 2^(i / N) = scale (1 + tail), the table's 128 pairs as the library holds
  them). Lanes off the main path (tiny, large, inf, nan) call the library's exp itself. Used
  only where a check against the library's exp passes (exp_replica: once, on inputs that
  reach each of the table's entries, both signs of r and the path's ends), else the library's
  exp per lane; tests/test_belief_vector.py holds it to math.exp bit for bit.
*/
static const unsigned long long EXP_TAB[256] = {
    0x0000000000000000, 0x3ff0000000000000, 0x3c9b3b4f1a88bf6e, 0x3feff63da9fb3335,
    0xbc7160139cd8dc5d, 0x3fefec9a3e778061, 0xbc905e7a108766d1, 0x3fefe315e86e7f85,
    0x3c8cd2523567f613, 0x3fefd9b0d3158574, 0xbc8bce8023f98efa, 0x3fefd06b29ddf6de,
    0x3c60f74e61e6c861, 0x3fefc74518759bc8, 0x3c90a3e45b33d399, 0x3fefbe3ecac6f383,
    0x3c979aa65d837b6d, 0x3fefb5586cf9890f, 0x3c8eb51a92fdeffc, 0x3fefac922b7247f7,
    0x3c3ebe3d702f9cd1, 0x3fefa3ec32d3d1a2, 0xbc6a033489906e0b, 0x3fef9b66affed31b,
    0xbc9556522a2fbd0e, 0x3fef9301d0125b51, 0xbc5080ef8c4eea55, 0x3fef8abdc06c31cc,
    0xbc91c923b9d5f416, 0x3fef829aaea92de0, 0x3c80d3e3e95c55af, 0x3fef7a98c8a58e51,
    0xbc801b15eaa59348, 0x3fef72b83c7d517b, 0xbc8f1ff055de323d, 0x3fef6af9388c8dea,
    0x3c8b898c3f1353bf, 0x3fef635beb6fcb75, 0xbc96d99c7611eb26, 0x3fef5be084045cd4,
    0x3c9aecf73e3a2f60, 0x3fef54873168b9aa, 0xbc8fe782cb86389d, 0x3fef4d5022fcd91d,
    0x3c8a6f4144a6c38d, 0x3fef463b88628cd6, 0x3c807a05b0e4047d, 0x3fef3f49917ddc96,
    0x3c968efde3a8a894, 0x3fef387a6e756238, 0x3c875e18f274487d, 0x3fef31ce4fb2a63f,
    0x3c80472b981fe7f2, 0x3fef2b4565e27cdd, 0xbc96b87b3f71085e, 0x3fef24dfe1f56381,
    0x3c82f7e16d09ab31, 0x3fef1e9df51fdee1, 0xbc3d219b1a6fbffa, 0x3fef187fd0dad990,
    0x3c8b3782720c0ab4, 0x3fef1285a6e4030b, 0x3c6e149289cecb8f, 0x3fef0cafa93e2f56,
    0x3c834d754db0abb6, 0x3fef06fe0a31b715, 0x3c864201e2ac744c, 0x3fef0170fc4cd831,
    0x3c8fdd395dd3f84a, 0x3feefc08b26416ff, 0xbc86a3803b8e5b04, 0x3feef6c55f929ff1,
    0xbc924aedcc4b5068, 0x3feef1a7373aa9cb, 0xbc9907f81b512d8e, 0x3feeecae6d05d866,
    0xbc71d1e83e9436d2, 0x3feee7db34e59ff7, 0xbc991919b3ce1b15, 0x3feee32dc313a8e5,
    0x3c859f48a72a4c6d, 0x3feedea64c123422, 0xbc9312607a28698a, 0x3feeda4504ac801c,
    0xbc58a78f4817895b, 0x3feed60a21f72e2a, 0xbc7c2c9b67499a1b, 0x3feed1f5d950a897,
    0x3c4363ed60c2ac11, 0x3feece086061892d, 0x3c9666093b0664ef, 0x3feeca41ed1d0057,
    0x3c6ecce1daa10379, 0x3feec6a2b5c13cd0, 0x3c93ff8e3f0f1230, 0x3feec32af0d7d3de,
    0x3c7690cebb7aafb0, 0x3feebfdad5362a27, 0x3c931dbdeb54e077, 0x3feebcb299fddd0d,
    0xbc8f94340071a38e, 0x3feeb9b2769d2ca7, 0xbc87deccdc93a349, 0x3feeb6daa2cf6642,
    0xbc78dec6bd0f385f, 0x3feeb42b569d4f82, 0xbc861246ec7b5cf6, 0x3feeb1a4ca5d920f,
    0x3c93350518fdd78e, 0x3feeaf4736b527da, 0x3c7b98b72f8a9b05, 0x3feead12d497c7fd,
    0x3c9063e1e21c5409, 0x3feeab07dd485429, 0x3c34c7855019c6ea, 0x3feea9268a5946b7,
    0x3c9432e62b64c035, 0x3feea76f15ad2148, 0xbc8ce44a6199769f, 0x3feea5e1b976dc09,
    0xbc8c33c53bef4da8, 0x3feea47eb03a5585, 0xbc845378892be9ae, 0x3feea34634ccc320,
    0xbc93cedd78565858, 0x3feea23882552225, 0x3c5710aa807e1964, 0x3feea155d44ca973,
    0xbc93b3efbf5e2228, 0x3feea09e667f3bcd, 0xbc6a12ad8734b982, 0x3feea012750bdabf,
    0xbc6367efb86da9ee, 0x3fee9fb23c651a2f, 0xbc80dc3d54e08851, 0x3fee9f7df9519484,
    0xbc781f647e5a3ecf, 0x3fee9f75e8ec5f74, 0xbc86ee4ac08b7db0, 0x3fee9f9a48a58174,
    0xbc8619321e55e68a, 0x3fee9feb564267c9, 0x3c909ccb5e09d4d3, 0x3feea0694fde5d3f,
    0xbc7b32dcb94da51d, 0x3feea11473eb0187, 0x3c94ecfd5467c06b, 0x3feea1ed0130c132,
    0x3c65ebe1abd66c55, 0x3feea2f336cf4e62, 0xbc88a1c52fb3cf42, 0x3feea427543e1a12,
    0xbc9369b6f13b3734, 0x3feea589994cce13, 0xbc805e843a19ff1e, 0x3feea71a4623c7ad,
    0xbc94d450d872576e, 0x3feea8d99b4492ed, 0x3c90ad675b0e8a00, 0x3feeaac7d98a6699,
    0x3c8db72fc1f0eab4, 0x3feeace5422aa0db, 0xbc65b6609cc5e7ff, 0x3feeaf3216b5448c,
    0x3c7bf68359f35f44, 0x3feeb1ae99157736, 0xbc93091fa71e3d83, 0x3feeb45b0b91ffc6,
    0xbc5da9b88b6c1e29, 0x3feeb737b0cdc5e5, 0xbc6c23f97c90b959, 0x3feeba44cbc8520f,
    0xbc92434322f4f9aa, 0x3feebd829fde4e50, 0xbc85ca6cd7668e4b, 0x3feec0f170ca07ba,
    0x3c71affc2b91ce27, 0x3feec49182a3f090, 0x3c6dd235e10a73bb, 0x3feec86319e32323,
    0xbc87c50422622263, 0x3feecc667b5de565, 0x3c8b1c86e3e231d5, 0x3feed09bec4a2d33,
    0xbc91bbd1d3bcbb15, 0x3feed503b23e255d, 0x3c90cc319cee31d2, 0x3feed99e1330b358,
    0x3c8469846e735ab3, 0x3feede6b5579fdbf, 0xbc82dfcd978e9db4, 0x3feee36bbfd3f37a,
    0x3c8c1a7792cb3387, 0x3feee89f995ad3ad, 0xbc907b8f4ad1d9fa, 0x3feeee07298db666,
    0xbc55c3d956dcaeba, 0x3feef3a2b84f15fb, 0xbc90a40e3da6f640, 0x3feef9728de5593a,
    0xbc68d6f438ad9334, 0x3feeff76f2fb5e47, 0xbc91eee26b588a35, 0x3fef05b030a1064a,
    0x3c74ffd70a5fddcd, 0x3fef0c1e904bc1d2, 0xbc91bdfbfa9298ac, 0x3fef12c25bd71e09,
    0x3c736eae30af0cb3, 0x3fef199bdd85529c, 0x3c8ee3325c9ffd94, 0x3fef20ab5fffd07a,
    0x3c84e08fd10959ac, 0x3fef27f12e57d14b, 0x3c63cdaf384e1a67, 0x3fef2f6d9406e7b5,
    0x3c676b2c6c921968, 0x3fef3720dcef9069, 0xbc808a1883ccb5d2, 0x3fef3f0b555dc3fa,
    0xbc8fad5d3ffffa6f, 0x3fef472d4a07897c, 0xbc900dae3875a949, 0x3fef4f87080d89f2,
    0x3c74a385a63d07a7, 0x3fef5818dcfba487, 0xbc82919e2040220f, 0x3fef60e316c98398,
    0x3c8e5a50d5c192ac, 0x3fef69e603db3285, 0x3c843a59ac016b4b, 0x3fef7321f301b460,
    0xbc82d52107b43e1f, 0x3fef7c97337b9b5f, 0xbc892ab93b470dc9, 0x3fef864614f5a129,
    0x3c74b604603a88d3, 0x3fef902ee78b3ff6, 0x3c83c5ec519d7271, 0x3fef9a51fbc74c83,
    0xbc8ff7128fd391f0, 0x3fefa4afa2a490da, 0xbc8dae98e223747d, 0x3fefaf482d8e67f1,
    0x3c8ec3bc41aa2008, 0x3fefba1bee615a27, 0x3c842b94c3a9eb32, 0x3fefc52b376bba97,
    0x3c8a64a931d185ee, 0x3fefd0765b6e4540, 0xbc8e37bae43be3ed, 0x3fefdbfdad9cbe14,
    0x3c77893b4d91cd9d, 0x3fefe7c1819e90d8, 0x3c5305c14160cc89, 0x3feff3c22b8f71f1,
};
static const unsigned long long EXP_CONSTANTS[8] = {
    0x40671547652b82fe, /* N / ln 2 */
    0xbf762e42fefa0000, /* -ln 2 / N, its high part */
    0xbd0cf79abc9e3b3a, /* ... its low part */
    0x3fdffffffffffdbd, /* C2 */
    0x3fc555555555543c, /* C3 */
    0x3fa55555cf172b91, /* C4 */
    0x3f81111167a4d017, /* C5 */
    0x4338000000000000, /* shift, 1.5 2^52 */
};

/* exp over four lanes on the main path (every lane, whatever its x). */
VECTOR_TARGET static inline __m256d exp_main_v(__m256d x) {
  const __m256d inv_ln2n = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[0]));
  const __m256d neg_hi = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[1]));
  const __m256d neg_lo = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[2]));
  const __m256d c2 = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[3]));
  const __m256d c3 = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[4]));
  const __m256d c4 = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[5]));
  const __m256d c5 = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[6]));
  const __m256d shift = _mm256_castsi256_pd(_mm256_set1_epi64x((long long)EXP_CONSTANTS[7]));
  __m256d kd = _mm256_fmadd_pd(x, inv_ln2n, shift);
  const __m256i ki = _mm256_castpd_si256(kd);
  kd = _mm256_sub_pd(kd, shift);
  __m256d r = _mm256_fmadd_pd(kd, neg_hi, x);
  r = _mm256_fmadd_pd(kd, neg_lo, r);
  const __m256i at = _mm256_slli_epi64(_mm256_and_si256(ki, _mm256_set1_epi64x(127)), 1);
  const __m256d tail = _mm256_i64gather_pd((const double*)EXP_TAB, at, 8);
  const __m256i sbits = _mm256_add_epi64(
      _mm256_i64gather_epi64((const long long*)EXP_TAB + 1, at, 8), _mm256_slli_epi64(ki, 45));
  const __m256d r2 = _mm256_mul_pd(r, r);
  const __m256d u = _mm256_fmadd_pd(_mm256_fmadd_pd(r, c3, c2), r2, _mm256_add_pd(r, tail));
  const __m256d tmp = _mm256_fmadd_pd(_mm256_mul_pd(r2, r2), _mm256_fmadd_pd(r, c5, c4), u);
  const __m256d scale = _mm256_castsi256_pd(sbits);
  return _mm256_fmadd_pd(scale, tmp, scale);
}

/* The lanes of x on exp's main path, |x| in [2^-54, 512) (a 4-bit mask; nan is off it). */
VECTOR_TARGET static inline int exp_main_lanes(__m256d x) {
  const __m256d a = _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
  const __m256d lo = _mm256_cmp_pd(a, _mm256_set1_pd(0x1p-54), _CMP_GE_OQ);
  const __m256d hi = _mm256_cmp_pd(a, _mm256_set1_pd(512.0), _CMP_LT_OQ);
  return _mm256_movemask_pd(_mm256_and_pd(lo, hi));
}

static int exp_replica_state = -1;

/* Whether exp_main_v gives the C library's exp here (checked once). */
VECTOR_TARGET static int exp_replica(void) {
  if (exp_replica_state >= 0) return exp_replica_state;
  int same = 1;
  /* Each table entry at both ends of its r range and inside, over the path's range: x =
     (k + f) ln 2 / N for k over [-94000, 94000) in steps of 127 (every residue mod N: 127 is
     -1 mod 128) and f in {-0.5, -0.49, -0.25, 0, 0.25, 0.49}, those inside [2^-54, 512):
     8 884 inputs, |x| up to 509 (the path's very ends, 2^-54 and just under 512, are held to
     the library by tests/test_belief_vector.py, not here). */
  static const double fractions[6] = {-0.5, -0.49, -0.25, 0.0, 0.25, 0.49};
  double x[4], got[4];
  int filled = 0;
  for (long k = -94000; k < 94000 && same; k += 127) {
    for (int f = 0; f < 6 && same; f++) {
      const double v = ((double)k + fractions[f]) * (0.69314718055994530942 / 128.0);
      if (!(fabs(v) >= 0x1p-54 && fabs(v) < 512.0)) continue;
      x[filled++] = v;
      if (filled < 4) continue;
      filled = 0;
      _mm256_storeu_pd(got, exp_main_v(_mm256_loadu_pd(x)));
      for (int lane = 0; lane < 4; lane++)
        if (got[lane] != exp(x[lane])) same = 0;
    }
  }
  exp_replica_state = same;
  return same;
}

/* The lanes of a 4-bit mask as a vector mask. */
VECTOR_TARGET static inline __m256d lanes_of(int bits) {
  const __m256i lane = _mm256_setr_epi64x(1, 2, 4, 8);
  return _mm256_castsi256_pd(
      _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(bits), lane), lane));
}

/* exp(x) in the lanes of `wanted` (a 4-bit mask; the others 0): exp_main_v where the lane
   is on the main path and the replica holds, else the C library's exp. */
VECTOR_TARGET static inline __m256d exp_v(__m256d x, int wanted) {
  int library = wanted;
  __m256d r = _mm256_setzero_pd();
  if (exp_replica()) {
    library = wanted & ~exp_main_lanes(x);
    if (wanted & ~library) r = _mm256_and_pd(exp_main_v(x), lanes_of(wanted & ~library));
  }
  if (library) {
    double xs[4], rs[4];
    _mm256_storeu_pd(xs, x);
    _mm256_storeu_pd(rs, r);
    for (int k = 0; k < 4; k++)
      if (library >> k & 1) rs[k] = exp(xs[k]);
    r = _mm256_loadu_pd(rs);
  }
  return r;
}

/*
  CDF_OF over four lanes: ndtr_inline lane by lane (its erf branch for |x| < 1 is x T(x^2) /
  U(x^2) for either sign: a sign flipped in and out of a product and a quotient is exact),
  exp (exp_v, the C library's bits) only in the lanes where the scalar code calls it; 1
  above 8.5, 0 below -40, nan kept.
*/
VECTOR_TARGET static __m256d cdf_of_v(__m256d zk) {
  const __m256d sign = _mm256_set1_pd(-0.0), one = _mm256_set1_pd(1.0);
  const __m256d half = _mm256_set1_pd(0.5);
  const __m256d high = _mm256_cmp_pd(zk, _mm256_set1_pd(8.5), _CMP_GT_OQ);
  const __m256d low = _mm256_cmp_pd(zk, _mm256_set1_pd(-40.0), _CMP_LT_OQ);
  const __m256d nan = _mm256_cmp_pd(zk, zk, _CMP_UNORD_Q);
  const int skip = _mm256_movemask_pd(_mm256_or_pd(_mm256_or_pd(high, low), nan));
  const __m256d x = _mm256_mul_pd(zk, _mm256_set1_pd(M_SQRT1_2));
  const __m256d a = _mm256_andnot_pd(sign, x);
  const __m256d small = _mm256_cmp_pd(a, one, _CMP_LT_OQ);
  const int small_bits = _mm256_movemask_pd(small);
  __m256d r = _mm256_setzero_pd();
  if (small_bits & ~skip) {
    const __m256d z = _mm256_mul_pd(x, x);
    const __m256d erf = _mm256_div_pd(_mm256_mul_pd(x, polevl_v(z, NDTR_T, 4)),
                                      p1evl_v(z, NDTR_U, 5));
    r = _mm256_add_pd(half, _mm256_mul_pd(half, erf));
  }
  const int tail_bits = ~small_bits & ~skip & 15;
  if (tail_bits) {
    const __m256d arg = _mm256_mul_pd(_mm256_xor_pd(a, sign), a); /* -a * a */
    const int under = _mm256_movemask_pd(
        _mm256_cmp_pd(arg, _mm256_set1_pd(-CEPHES_MAXLOG), _CMP_LT_OQ));
    const __m256d e = exp_v(arg, tail_bits & ~under); /* 0 where erfc underflows */
    const __m256d big = _mm256_cmp_pd(a, _mm256_set1_pd(8.0), _CMP_GE_OQ);
    __m256d p, q;
    if (_mm256_movemask_pd(big) & tail_bits) {
      p = _mm256_blendv_pd(polevl_v(a, NDTR_P, 8), polevl_v(a, NDTR_R, 5), big);
      q = _mm256_blendv_pd(p1evl_v(a, NDTR_Q, 8), p1evl_v(a, NDTR_S, 6), big);
    } else {
      p = polevl_v(a, NDTR_P, 8);
      q = p1evl_v(a, NDTR_Q, 8);
    }
    const __m256d ep = _mm256_mul_pd(e, p);
    const __m256d y = _mm256_mul_pd(half, _mm256_div_pd(ep, q));
    const __m256d positive = _mm256_cmp_pd(x, _mm256_setzero_pd(), _CMP_GT_OQ);
    r = _mm256_blendv_pd(_mm256_blendv_pd(y, _mm256_sub_pd(one, y), positive), r, small);
  }
  r = _mm256_blendv_pd(r, one, high);
  r = _mm256_blendv_pd(r, _mm256_setzero_pd(), low);
  return _mm256_blendv_pd(r, zk, nan);
}

VECTOR_TARGET static void ndtr_lanes(const double* x, double* out) {
  _mm256_storeu_pd(out, cdf_of_v(_mm256_loadu_pd(x)));
}

VECTOR_TARGET static void exp_lanes(const double* x, double* out) {
  _mm256_storeu_pd(out, exp_v(_mm256_loadu_pd(x), 15));
}

VECTOR_TARGET static int exp_replica_checked(void) { return exp_replica(); }

/* BLAS_DOT_BODY with the 16 accumulators as four vectors (lane k mod 16 is vector (k / 4)
   mod 4's lane k mod 4: the same fused chains), cdf != 0 with f = CDF_OF. */
VECTOR_TARGET static double blas_dot_v(long n, const double* w, const double* z, int cdf) {
  __m256d acc[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(),
                    _mm256_setzero_pd()};
  const long blocked = n & ~15L;
  for (long k = 0; k < blocked; k += 4) {
    __m256d f = _mm256_loadu_pd(z + k);
    if (cdf) f = cdf_of_v(f);
    acc[(k >> 2) & 3] = _mm256_fmadd_pd(_mm256_loadu_pd(w + k), f, acc[(k >> 2) & 3]);
  }
  double a[16];
  for (int v = 0; v < 4; v++) _mm256_storeu_pd(a + 4 * v, acc[v]);
  const double even = ((a[0] + a[2]) + (a[4] + a[6])) + ((a[8] + a[10]) + (a[12] + a[14]));
  const double odd = ((a[1] + a[3]) + (a[5] + a[7])) + ((a[9] + a[11]) + (a[13] + a[15]));
  double dot = even + odd;
  for (long k = blocked; k < n; k++) {
    const double zk = z[k];
    dot += (cdf ? CDF_OF(zk) : zk) * w[k];
  }
  return dot;
}
#endif

static double cdf_sum_any(long n, const double* w, const double* z) {
#if HAS_VECTOR
  if (uwoc_belief_vector(-1)) return blas_dot_v(n, w, z, 1);
#endif
  return cdf_sum(n, w, z);
}

static double dot_sum_any(long n, const double* w, const double* z) {
#if HAS_VECTOR
  if (uwoc_belief_vector(-1)) return blas_dot_v(n, w, z, 0);
#endif
  return dot_sum(n, w, z);
}

/* one(x[k]) over n doubles into out, with the vector kernels four at a time by lanes. */
static void elementwise(long n, const double* x, double* out, double (*one)(double),
                        void (*lanes)(const double*, double*)) {
  long k = 0;
#if HAS_VECTOR
  if (uwoc_belief_vector(-1))
    for (; k + 4 <= n; k += 4) lanes(x + k, out + k);
#else
  (void)lanes;
#endif
  for (; k < n; k++) out[k] = one(x[k]);
}

#if !HAS_VECTOR
#define exp_lanes NULL
#define ndtr_lanes NULL
#endif

/* exp over n doubles into out: with the vector kernels four at a time by exp_v (the C
   library's bits), else the library's exp (for the tests). */
void uwoc_belief_exp_into(long n, const double* x, double* out) {
  elementwise(n, x, out, exp, exp_lanes);
}

/* Whether the vector kernels' exp is the replica of the library's (1), or calls it (0). */
int uwoc_belief_exp_replica(void) {
#if HAS_VECTOR
  return uwoc_belief_vector(-1) ? exp_replica_checked() : 0;
#else
  return 0;
#endif
}

/* ndtr_inline over n doubles into out; with the vector kernels four at a time by cdf_of_v,
   whose shortcuts are ndtr's own values there (1 and 0 exactly past 8.5 and -40: its
   rounding and its underflow), so its lanes are ndtr's bits. */
void uwoc_belief_ndtr_into(long n, const double* x, double* out) {
  elementwise(n, x, out, uwoc_belief_ndtr, ndtr_lanes);
}

/*
  The diffusion's product c = a b of n x n row-major matrices, as numpy's dot of two such
  matrices adds it with OpenBLAS's dgemm on its Haswell-class kernel (which sees the
  column-major c^T = b^T a^T): each entry a fused multiply-add chain over the inner index m
  in order from 0, c[i][j] = fma(a[i][m], b[m][j], ..), then 1 c + 0 (alpha and beta,
  exact); except, with n odd, the last row's entries in columns below 4 floor(n / 4) (its
  kernel for a single column of c^T): four chains, m mod 4, over m below 8 floor(n / 8),
  the rest of m onto the first in order, then (c0 + c1) + (c2 + c3). tests/test_belief_native.py
  holds it to numpy's dot bit for bit. The fused multiply-add is the processor's where it has
  one (four entries of a row a vector, the functions compiled for it, chosen once), else
  libm's (the same result, slower).
*/
static void product_libm(int n, const double* a, const double* b, double* c) {
  for (int i = 0; i < n; i++) {
    const double* ai = a + (size_t)i * n;
    double* ci = c + (size_t)i * n;
    for (int j = 0; j < n; j++) ci[j] = 0.0;
    for (int m = 0; m < n; m++) {
      const double x = ai[m];
      const double* bm = b + (size_t)m * n;
      for (int j = 0; j < n; j++) ci[j] = fma(x, bm[j], ci[j]);
    }
  }
  if (n % 2 == 0) return;
  const double* ai = a + (size_t)(n - 1) * n;
  const int blocked = n & ~7;
  for (int j = 0; j < (n & ~3); j++) {
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    for (int m = 0; m < blocked; m++) s[m & 3] = fma(ai[m], b[(size_t)m * n + j], s[m & 3]);
    for (int m = blocked; m < n; m++) s[0] = fma(ai[m], b[(size_t)m * n + j], s[0]);
    c[(size_t)(n - 1) * n + j] = (s[0] + s[1]) + (s[2] + s[3]);
  }
}

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>

/* product_libm with a row's entries in 256-bit vectors, 32 columns (eight vectors) held over
   the inner loop; lanes past the row's end are computed on what follows it and not stored
   (loaded masked where that would pass the end of b). */
__attribute__((target("avx2,fma"))) static void product_fma(int n, const double* a,
                                                           const double* b, double* c) {
  const size_t size = (size_t)n * n;
  for (int j = 0; j < n; j += 32) {
    const int r = n - j < 32 ? n - j : 32;  /* the block's columns */
    __m256i mask[8];
    for (int v = 0; v < 8; v++)
      mask[v] = _mm256_set_epi64x(4 * v + 3 < r ? -1 : 0, 4 * v + 2 < r ? -1 : 0,
                                  4 * v + 1 < r ? -1 : 0, 4 * v < r ? -1 : 0);
    /* Rows m of b whose 32 entries from column j lie inside b. */
    int safe = 0;
    while (safe < n && (size_t)safe * n + j + 32 <= size) safe++;
    for (int i = 0; i < n; i++) {
      const double* ai = a + (size_t)i * n;
      __m256d s0 = _mm256_setzero_pd(), s1 = s0, s2 = s0, s3 = s0, s4 = s0, s5 = s0, s6 = s0,
              s7 = s0;
      int m = 0;
      for (; m < safe; m++) {
        const __m256d x = _mm256_broadcast_sd(ai + m);
        const double* bm = b + (size_t)m * n + j;
        s0 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm), s0);
        s1 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 4), s1);
        s2 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 8), s2);
        s3 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 12), s3);
        s4 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 16), s4);
        s5 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 20), s5);
        s6 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 24), s6);
        s7 = _mm256_fmadd_pd(x, _mm256_loadu_pd(bm + 28), s7);
      }
      for (; m < n; m++) {
        const __m256d x = _mm256_broadcast_sd(ai + m);
        const double* bm = b + (size_t)m * n + j;
        s0 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm, mask[0]), s0);
        s1 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 4, mask[1]), s1);
        s2 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 8, mask[2]), s2);
        s3 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 12, mask[3]), s3);
        s4 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 16, mask[4]), s4);
        s5 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 20, mask[5]), s5);
        s6 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 24, mask[6]), s6);
        s7 = _mm256_fmadd_pd(x, _mm256_maskload_pd(bm + 28, mask[7]), s7);
      }
      double* ci = c + (size_t)i * n + j;
      const __m256d sums[8] = {s0, s1, s2, s3, s4, s5, s6, s7};
      for (int v = 0; v < 8 && 4 * v < r; v++) {
        if (4 * v + 4 <= r) _mm256_storeu_pd(ci + 4 * v, sums[v]);
        else _mm256_maskstore_pd(ci + 4 * v, mask[v], sums[v]);
      }
    }
  }
  if (n % 2 == 0) return;
  const double* ai = a + (size_t)(n - 1) * n;
  const int blocked = n & ~7;
  for (int j = 0; j + 4 <= n; j += 4) {
    __m256d s0 = _mm256_setzero_pd(), s1 = s0, s2 = s0, s3 = s0;
    for (int m = 0; m < blocked; m += 4) {
      const double* bm = b + (size_t)m * n + j;
      s0 = _mm256_fmadd_pd(_mm256_broadcast_sd(ai + m), _mm256_loadu_pd(bm), s0);
      s1 = _mm256_fmadd_pd(_mm256_broadcast_sd(ai + m + 1), _mm256_loadu_pd(bm + n), s1);
      s2 = _mm256_fmadd_pd(_mm256_broadcast_sd(ai + m + 2), _mm256_loadu_pd(bm + 2 * n), s2);
      s3 = _mm256_fmadd_pd(_mm256_broadcast_sd(ai + m + 3), _mm256_loadu_pd(bm + 3 * n), s3);
    }
    for (int m = blocked; m < n; m++)
      s0 = _mm256_fmadd_pd(_mm256_broadcast_sd(ai + m), _mm256_loadu_pd(b + (size_t)m * n + j),
                           s0);
    _mm256_storeu_pd(c + (size_t)(n - 1) * n + j,
                     _mm256_add_pd(_mm256_add_pd(s0, s1), _mm256_add_pd(s2, s3)));
  }
}

static void product(int n, const double* a, const double* b, double* c, int portable) {
  static int has_fma = -1;
  if (has_fma < 0) has_fma = __builtin_cpu_supports("fma") && __builtin_cpu_supports("avx2");
  if (has_fma && !portable) product_fma(n, a, b, c);
  else product_libm(n, a, b, c);
}
#else
static void product(int n, const double* a, const double* b, double* c, int portable) {
  product_libm(n, a, b, c);
}
#endif

/*
  The bearing's diffusion of the weights w (belief.py's _advance, two axes): out = (k0 w) k1,
  k0 the pan axis's kernel and k1 the tilt's kept transposed, tmp the intermediate k0 w (each
  n x n, row-major), each product as numpy's dot adds it (product; portable != 0: libm's
  fused multiply-add whatever the processor has, for the tests).
*/
void uwoc_belief_diffuse(int n, const double* k0, const double* k1, const double* w,
                         double* tmp, double* out, int portable) {
  product(n, k0, w, tmp, portable);
  product(n, tmp, k1, out, portable);
}

/* uwoc_belief_moments' out on two axes from the pan's sums, the sum of w log g and the
   columns' sums col (the tilt marginal's sums of hu1 and hu1^2 added over j in order). */
static inline void tilt_moments(int n, const double* col, const double* hu1, double m0,
                                double m02, double wlg, double* out) {
  double m1 = 0.0, m12 = 0.0;
  for (int j = 0; j < n; j++) {
    m1 += col[j] * hu1[j];
    m12 += col[j] * (hu1[j] * hu1[j]);
  }
  out[0] = m0; out[1] = m02; out[2] = m1; out[3] = m12; out[4] = wlg;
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
    tilt_moments(n, col, hu1, m0, m02, wlg, out);
    return;
  }
  out[0] = m0; out[1] = m02; out[2] = m1; out[3] = m12; out[4] = wlg;
}

#if HAS_VECTOR
/* The update's first pass over the whole vectors of row i of a two-axis grid (n columns):
   per column the table index (long)(sqrt(sq0 + sq1[j]) per_theta + 0.5), at most table_n - 1
   (the clip taken on the double: the same index), log g and the widening gathered from the
   tables. Returns the first column not done (the scalar loop takes the rest). */
VECTOR_TARGET static int lookup_row_v(int n, double sq0, const double* sq1, double per_theta,
                                      const double* log_table, long table_n,
                                      const double* widen_table, double* lg, double* wd) {
  const __m256d s0 = _mm256_set1_pd(sq0), per = _mm256_set1_pd(per_theta);
  const __m256d half = _mm256_set1_pd(0.5), last = _mm256_set1_pd((double)(table_n - 1));
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const __m256d r = _mm256_sqrt_pd(_mm256_add_pd(s0, _mm256_loadu_pd(sq1 + j)));
    const __m256d at = _mm256_min_pd(_mm256_add_pd(_mm256_mul_pd(r, per), half), last);
    const __m128i index = _mm256_cvttpd_epi32(at);
    _mm256_storeu_pd(lg + j, _mm256_i32gather_pd(log_table, index, 8));
    _mm256_storeu_pd(wd + j, _mm256_i32gather_pd(widen_table, index, 8));
  }
  return j;
}

/* The update's second pass on a lit sample over the whole vectors of a row of a two-axis
   grid (n nodes; q0 + lq1[j] the quadrant's terms when lq1 is not NULL): the scalar loop's
   arithmetic per node. Returns the first column not done (the scalar loop takes the rest). */
VECTOR_TARGET static int terms_row_v(int n, double* l, const double* log_g, double* widen,
                                     double* post, double* z_pred, const double* lq1, double q0, int init_l, double log_v,
                                     double s, double p_l, double inv_sd0) {
  const __m256d lv = _mm256_set1_pd(log_v), sv = _mm256_set1_pd(s);
  const __m256d minus_half = _mm256_set1_pd(-0.5), pl = _mm256_set1_pd(p_l);
  const __m256d inv = _mm256_set1_pd(inv_sd0), q0v = _mm256_set1_pd(q0);
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const __m256d lg = _mm256_loadu_pd(log_g + j);
    __m256d lj = _mm256_loadu_pd(l + j);
    if (init_l) lj = _mm256_sub_pd(lv, lg);
    const __m256d d = _mm256_sub_pd(_mm256_sub_pd(lv, lj), lg);
    if (z_pred) _mm256_storeu_pd(z_pred + j, _mm256_mul_pd(d, inv));
    const __m256d s_node = _mm256_add_pd(_mm256_loadu_pd(widen + j), sv);
    __m256d ll = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(d, d), minus_half), s_node);
    if (lq1) ll = _mm256_add_pd(ll, _mm256_add_pd(q0v, _mm256_loadu_pd(lq1 + j)));
    _mm256_storeu_pd(post + j, ll);
    _mm256_storeu_pd(widen + j, s_node);
    if (p_l != 0.0) lj = _mm256_add_pd(lj, _mm256_mul_pd(d, _mm256_div_pd(pl, s_node)));
    if (init_l || p_l != 0.0) _mm256_storeu_pd(l + j, lj);
  }
  return j;
}

/* The posterior's normalisation (post *= scale) and uwoc_belief_moments of it with log_g
   on a two-axis grid (n x n) in one pass: each row's entries scaled four at a time, the
   row's sums of w and w log g added node by node in order, the columns' sums over the rows
   in order (the same sums as the two passes). */
VECTOR_TARGET static void scaled_moments_v(int n, double* post, double scale,
                                           const double* hu0, const double* hu1,
                                           const double* log_g, double* out) {
  const __m256d sv = _mm256_set1_pd(scale);
  double m0 = 0.0, m02 = 0.0, wlg = 0.0, pw[4], pl[4];
  double col[n];
  for (int j = 0; j < n; j++) col[j] = 0.0;
  for (int i = 0; i < n; i++) {
    double* row = post + (size_t)i * n;
    const double* lg = log_g + (size_t)i * n;
    double r = 0.0;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
      const __m256d v = _mm256_mul_pd(_mm256_loadu_pd(row + j), sv);
      _mm256_storeu_pd(row + j, v);
      _mm256_storeu_pd(col + j, _mm256_add_pd(_mm256_loadu_pd(col + j), v));
      _mm256_storeu_pd(pw, v);
      _mm256_storeu_pd(pl, _mm256_mul_pd(v, _mm256_loadu_pd(lg + j)));
      for (int k = 0; k < 4; k++) {
        r += pw[k];
        wlg += pl[k];
      }
    }
    for (; j < n; j++) {
      const double v = row[j] * scale;
      row[j] = v;
      r += v;
      wlg += v * lg[j];
      col[j] += v;
    }
    m0 += r * hu0[i];
    m02 += r * (hu0[i] * hu0[i]);
  }
  tilt_moments(n, col, hu1, m0, m02, wlg, out);
}

/* The update's third pass on a lit sample over the whole vectors of the grid's size nodes:
   post[at] = w[at] (ll < negligible ? outlier : exp(ll) sqrt(s / s_node) + outlier) with ll
   the log-likelihood post holds and s_node widen's, exp by exp_v (the library's bits), each
   node's posterior added onto *total in node order. Returns the first node not done. */
VECTOR_TARGET static size_t posterior_v(size_t size, const double* w, const double* widen,
                                        double s, double negligible, double outlier,
                                        double* post, double* total) {
  const __m256d sv = _mm256_set1_pd(s), neg = _mm256_set1_pd(negligible);
  const __m256d least = _mm256_set1_pd(outlier);
  double sum = *total, p[4];
  size_t at = 0;
  for (; at + 4 <= size; at += 4) {
    const __m256d ll = _mm256_loadu_pd(post + at);
    const __m256d low = _mm256_cmp_pd(ll, neg, _CMP_LT_OQ);
    const int wanted = ~_mm256_movemask_pd(low) & 15;
    __m256d f = least;
    if (wanted) {
      const __m256d root = _mm256_sqrt_pd(_mm256_div_pd(sv, _mm256_loadu_pd(widen + at)));
      const __m256d g = _mm256_add_pd(_mm256_mul_pd(exp_v(ll, wanted), root), least);
      f = _mm256_blendv_pd(g, least, low);
    }
    const __m256d pv = _mm256_mul_pd(_mm256_loadu_pd(w + at), f);
    _mm256_storeu_pd(post + at, pv);
    _mm256_storeu_pd(p, pv);
    sum += p[0];
    sum += p[1];
    sum += p[2];
    sum += p[3];
  }
  *total = sum;
  return at;
}
#endif

/*
  One sample's update. Reads the prior weights w and the gain per node l; writes the
  posterior into post (normalised when its total is positive and finite) and log g per
  node into log_g, and into out[9]: out[0] the total of prior times likelihood (the caller
  keeps the prior when it is not positive and finite), out[1 .. 5] uwoc_belief_moments of
  the weights kept (post, or w when the total is not positive and finite) with log_g.

  Per node, log g is the nearest entry of log_table[0 .. table_n - 1] (per_theta entries
  per deg) at the node's angle off the detector's axis, |off_0| or |off|.
  dark == 0, a lit sample: log_v = log V; init_l != 0 first sets l = log_v - log g (the
  first sample's own explanation); d = (log_v - l) - log g, s_node = widen + s with widen
  the node's entry of widen_table (the same index as log g's: the response's change across
  the node's cell), ll = (d^2 (-0.5)) / s_node, plus the quadrant terms lq0[i] + lq1[j]
  when q_theta is not NULL (uwoc_belief_qpd_terms of each axis's base and qpd0, qpd1 with
  var_q, on the table q_theta, q_values of q_n entries, written into lq[0 .. n - 1] and,
  two axes, lq[n .. 2 n - 1]); likelihood exp(ll) sqrt(s / s_node) + outlier; p_l != 0
  then moves l by d (p_l / s_node) (p_l = P_L, each node's gain by its own likelihood's
  variance). widen[size] is scratch (each node's widening, then s_node).
  predictive != 0 (a lit sample, l known): z_pred[at] = d inv_sd0 with the prior's l,
  out[6] = u, the prior predictive's CDF at the sample, sum w ndtr(z_pred) (cdf_sum), and
  out[7] = ndtri(u clipped to 1e-12 .. 1 - 1e-12) squared (belief.py's _predictive_nis);
  else both nan. out[8]: the posterior mean of L, sum of the weights kept times l as it is
  left, as numpy's vdot adds it (dot_sum; belief.py's log_gain).
  dark != 0: log_v is the dark level log(V + 2 sigma_n), s the spread, the likelihood
  ndtr(((log_v - l) - log g) / sqrt(s + widen)) + outlier; l unchanged.
*/
void uwoc_belief_update(int n_axes, int n, const double* log_table, long table_n,
                        double per_theta, double base0, double base1, const double* hu0,
                        const double* hu1, const double* w, double* l, double* post,
                        double* log_g, int dark, int init_l, double log_v, double s,
                        const double* q_theta, const double* q_values,
                        long q_n, double qpd0, double qpd1, double var_q, double* lq,
                        double outlier, double p_l, int predictive, double inv_sd0,
                        double* z_pred, double* out, const double* widen_table,
                        double* widen) {
  const int n1 = n_axes == 1 ? 1 : n;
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
     log-likelihood (kept in post) and the gain's update; the likelihood and the posterior.
     No library call in the first two keeps their values in registers. */
  double sq1[n1];  /* the squared offsets on the tilt axis, once per column (two axes) */
  if (n_axes != 1) {
    for (int j = 0; j < n; j++) {
      const double o1 = base1 - hu1[j];
      sq1[j] = o1 * o1;
    }
  }
  const int vec = n_axes != 1 && uwoc_belief_vector(-1);
  (void)vec;  /* read only with the vector kernels */
  for (int i = 0; i < n; i++) {
    const double o0 = base0 - hu0[i];
    double* lg = log_g + (size_t)i * n1;
    double* wd = widen + (size_t)i * n1;
    if (n_axes == 1) {
      long index = (long)(fabs(o0) * per_theta + 0.5);
      if (index > table_n - 1) index = table_n - 1;
      lg[0] = log_table[index];
      wd[0] = widen_table[index];
    } else {
      const double sq0 = o0 * o0;
      int j0 = 0;
#if HAS_VECTOR
      if (vec)
        j0 = lookup_row_v(n, sq0, sq1, per_theta, log_table, table_n, widen_table, lg, wd);
#endif
      for (int j = j0; j < n; j++) {
        long index = (long)(sqrt(sq0 + sq1[j]) * per_theta + 0.5);
        if (index > table_n - 1) index = table_n - 1;
        lg[j] = log_table[index];
        wd[j] = widen_table[index];
      }
    }
  }
  double total = 0.0;
  predictive = predictive && z_pred && !dark && !init_l;
  if (dark) {
    for (size_t at = 0; at < size; at++) {
      const double z = ((log_v - l[at]) - log_g[at]) / sqrt(s + widen[at]);
      post[at] = w[at] * (0.5 * erfc(-z * M_SQRT1_2) + outlier);
      total += post[at];
    }
  } else {
    for (int i = 0; i < n; i++) {
      const double q0 = lq0 ? lq0[i] : 0.0;
      const size_t row = (size_t)i * n1;
      int j0 = 0;
#if HAS_VECTOR
      if (vec)
        j0 = terms_row_v(n, l + row, log_g + row, widen + row, post + row,
                         predictive ? z_pred + row : NULL, lq0 ? lq1 : NULL, q0, init_l,
                         log_v, s, p_l, inv_sd0);
#endif
      for (int j = j0; j < n1; j++) {
        const size_t at = row + j;
        const double lg = log_g[at];
        if (init_l) l[at] = log_v - lg;
        const double d = (log_v - l[at]) - lg;
        if (predictive) z_pred[at] = d * inv_sd0;
        const double s_node = widen[at] + s;
        double ll = ((d * d) * -0.5) / s_node;
        if (lq0) ll = ll + (n_axes == 1 ? q0 : q0 + lq1[j]);
        post[at] = ll;
        widen[at] = s_node;
        if (p_l != 0.0) l[at] = l[at] + d * (p_l / s_node);
      }
    }
    size_t at0 = 0;
#if HAS_VECTOR
    if (vec) at0 = posterior_v(size, w, widen, s, negligible, outlier, post, &total);
#endif
    for (size_t at = at0; at < size; at++) {
      const double ll = post[at];
      post[at] = w[at] * (ll < negligible ? outlier : exp(ll) * sqrt(s / widen[at]) + outlier);
      total += post[at];
    }
  }
  const int kept = total > 0.0 && isfinite(total);
  out[0] = total;
#if HAS_VECTOR
  if (kept && vec) {
    scaled_moments_v(n, post, 1.0 / total, hu0, hu1, log_g, out + 1);
  } else
#endif
  {
    if (kept) {
      const double scale = 1.0 / total;
      for (size_t at = 0; at < size; at++) post[at] *= scale;
    }
    uwoc_belief_moments(n_axes, n, kept ? post : w, hu0, hu1, log_g, out + 1);
  }
  out[8] = dot_sum_any((long)size, kept ? post : w, l);
  out[6] = out[7] = NAN;
  if (predictive) {
    double u = cdf_sum_any((long)size, w, z_pred);
    out[6] = u;
    /* Python's max(u, 1e-12), then min(.., 1 - 1e-12); the square as Python's ** 2 (pow). */
    u = 1e-12 > u ? 1e-12 : u;
    u = (1.0 - 1e-12) < u ? (1.0 - 1e-12) : u;
    out[7] = pow(uwoc_belief_ndtri(u), 2.0);
  }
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
#if HAS_VECTOR
/* uwoc_belief_kernel four columns at a time: the entries e[|i - j|] gathered, each
   column's sum over i in order, then each entry times its column's 1 / sum. */
VECTOR_TARGET static void kernel_v(int n, const double* e, double* k) {
  double sums[n];
  for (int j = 0; j < n; j++) sums[j] = 0.0;
  const __m128i lanes = _mm_setr_epi32(0, 1, 2, 3);
  for (int i = 0; i < n; i++) {
    double* ki = k + (size_t)i * n;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
      const __m128i d = _mm_abs_epi32(_mm_sub_epi32(_mm_add_epi32(_mm_set1_epi32(j), lanes),
                                                   _mm_set1_epi32(i)));
      const __m256d v = _mm256_i32gather_pd(e, d, 8);
      _mm256_storeu_pd(ki + j, v);
      _mm256_storeu_pd(sums + j, _mm256_add_pd(_mm256_loadu_pd(sums + j), v));
    }
    for (; j < n; j++) {
      const double v = e[i > j ? i - j : j - i];
      ki[j] = v;
      sums[j] += v;
    }
  }
  for (int j = 0; j < n; j++) sums[j] = 1.0 / sums[j];
  for (int i = 0; i < n; i++) {
    double* ki = k + (size_t)i * n;
    int j = 0;
    for (; j + 4 <= n; j += 4)
      _mm256_storeu_pd(ki + j,
                       _mm256_mul_pd(_mm256_loadu_pd(ki + j), _mm256_loadu_pd(sums + j)));
    for (; j < n; j++) ki[j] = ki[j] * sums[j];
  }
}
#endif

void uwoc_belief_kernel(int n, const double* e, double* k) {
#if HAS_VECTOR
  if (uwoc_belief_vector(-1)) {
    kernel_v(n, e, k);
    return;
  }
#endif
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
/* uwoc_belief_view_cosines' entries from..n - 1 (each entry's arithmetic its own). */
static void view_cosines_from(int n_axes, int n, int from, double big_r, double a,
                              double* out) {
  /* (R + a) ** 2 as Python takes it: libm's pow. */
  const double stop = pow(big_r + a, 2.0);
  const double step = stop / (double)(n - 1);
  const double rr = big_r * big_r, aa = a * a;
  for (int i = from; i < n; i++) {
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

void uwoc_belief_view_cosines(int n_axes, int n, double big_r, double a, double* out) {
  view_cosines_from(n_axes, n, 0, big_r, a, out);
}

/* FLAT_MARGIN: how far inside R - a (relative) an entry's r must be for the table's
   shortcut to take it as flat without its cosine. */
#define FLAT_MARGIN 1e-6

/* How many leading entries of the in-view table (n entries, scan radius a, in-view radius
   big_r) are certain to have their cosines clipped to the flat part's (two axes: c = 1; one
   axis: lo = -1 and hi = 1): those with r^2 = i (R + a)^2 / (n - 1) at most ((R - a) (1 -
   FLAT_MARGIN))^2, where the exact cosine is past 1 by about FLAT_MARGIN (R - a) / a, far
   more than the few roundings of its arithmetic (relative 1e-16 of R^2 / (r a)); none
   unless 0 < a < R (1 - FLAT_MARGIN). The last entry (r = R + a) is never one. */
static int view_flat_entries(int n, double big_r, double a) {
  if (!(a > 0.0 && a < big_r * (1.0 - FLAT_MARGIN))) return 0;
  const double step = pow(big_r + a, 2.0) / (double)(n - 1);
  const double inner = (big_r - a) * (1.0 - FLAT_MARGIN), inner2 = inner * inner;
  int flat = 0;
  while (flat < n - 1 && (double)flat * step + 0.0 <= inner2) flat++;
  return flat;
}

/*
  The in-view table itself (belief.py's _in_view_table with a > 0) in one pass: the cosines
  of uwoc_belief_view_cosines into scratch (n, or 2 n with one axis), then per entry numpy's
  steps, each rounded: one axis (acos(lo) - acos(hi)) / pi, two 1 - acos(c) / pi. A cosine
  clipped to +-1 takes acos(+-1) computed once (the same bits as the call per entry).
*/
void uwoc_belief_view_table(int n_axes, int n, double big_r, double a, double* scratch,
                            double* out) {
  const double acos_one = acos(1.0), acos_minus_one = acos(-1.0);
  /* The flat part's leading entries (view_flat_entries) take the value their clipped
     cosines give, made once: the same bits without a cosine or an arc cosine each (the
     in-view table is made again each time the scan's radius moves 1 %). */
  const int flat = view_flat_entries(n, big_r, a);
  const double flat_value = n_axes == 1 ? (acos_minus_one - acos_one) / M_PI
                                        : 1.0 - acos_one / M_PI;
  for (int i = 0; i < flat; i++) out[i] = flat_value;
  view_cosines_from(n_axes, n, flat, big_r, a, scratch);
  for (int k = 0; k < (n_axes == 1 ? 2 : 1); k++) {
    for (int i = flat; i < n; i++) {
      const double c = scratch[k * n + i];
      scratch[k * n + i] = c == 1.0 ? acos_one : (c == -1.0 ? acos_minus_one : acos(c));
    }
  }
  for (int i = flat; i < n; i++)
    out[i] = n_axes == 1 ? (scratch[i] - scratch[n + i]) / M_PI : 1.0 - scratch[i] / M_PI;
}

/*
  The likelihood's widening per entry of the response table (belief.py's _widen_table): over
  the n entries of log g, out[j] = (lg[min(j + h, n - 1)] - lg[|j - h|])^2 (1 / 12), at most
  cap2 (the steepest slope's, (cap^2) / 12, as Python took it): numpy's steps, each rounded.
*/
#if HAS_VECTOR
/* uwoc_belief_widen_table's entries j from lo while j + 4 <= hi (hi <= n - h, lo >= h:
   both neighbours inside the table, lg[j + h] - lg[j - h]); returns the first not done. */
VECTOR_TARGET static long widen_middle_v(long lo, long hi, const double* lg, long h,
                                         double cap2, double* out) {
  const __m256d twelfth = _mm256_set1_pd(1.0 / 12.0), cap = _mm256_set1_pd(cap2);
  long j = lo;
  for (; j + 4 <= hi; j += 4) {
    const __m256d change = _mm256_sub_pd(_mm256_loadu_pd(lg + j + h),
                                         _mm256_loadu_pd(lg + j - h));
    const __m256d v = _mm256_mul_pd(_mm256_mul_pd(change, change), twelfth);
    _mm256_storeu_pd(out + j, _mm256_min_pd(cap, v)); /* cap2 < v ? cap2 : v */
  }
  return j;
}
#endif

/* uwoc_belief_widen_table's entries from j while j < end. */
static void widen_entries(long n, const double* lg, long h, double cap2, long j, long end,
                          double* out) {
  const double twelfth = 1.0 / 12.0;
  for (; j < end; j++) {
    const double change = lg[j + h < n - 1 ? j + h : n - 1] - lg[j > h ? j - h : h - j];
    const double v = change * change * twelfth;
    out[j] = cap2 < v ? cap2 : v;
  }
}

void uwoc_belief_widen_table(long n, const double* lg, long h, double cap2, double* out) {
  long j = 0;
#if HAS_VECTOR
  if (uwoc_belief_vector(-1) && h >= 0 && n - h > h) {
    widen_entries(n, lg, h, cap2, 0, h, out);
    j = widen_middle_v(h, n - h, lg, h, cap2, out);
  }
#endif
  widen_entries(n, lg, h, cap2, j, n, out);
}

/* numpy's sum of n contiguous doubles (its pairwise summation: eight accumulators over
   blocks of at most 128, halves past that, split at a multiple of 8), onto 0. */
static double pairwise_sum(const double* a, long n) {
  if (n < 8) {
    double res = 0.0;
    for (long i = 0; i < n; i++) res += a[i];
    return res;
  }
  if (n <= 128) {
    double r[8];
    for (int k = 0; k < 8; k++) r[k] = a[k];
    long i;
    for (i = 8; i < n - (n % 8); i += 8)
      for (int k = 0; k < 8; k++) r[k] += a[i + k];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; i++) res += a[i];
    return res;
  }
  long n2 = n / 2;
  n2 -= n2 % 8;
  return pairwise_sum(a, n2) + pairwise_sum(a + n2, n - n2);
}

/*
  The re-zoom of the weights and gains (belief.py's _resample, two axes): with m0 the pan
  axis's interpolation matrix and m1t the tilt's transposed (n x n, row-major),
  w_new = (m0 w) m1t and wl_new = (m0 (w l)) m1t (each product as numpy's dot adds it,
  product), total = w_new's sum as numpy's; if total > 0 and finite, l_out = wl_new / w_new
  where w_new > 1e-300, else mean_l, and w_out = w_new / total (else w_out holds w_new,
  l_out is not written). tmp and wl are scratch. Returns total.
*/
double uwoc_belief_resample(int n, const double* m0, const double* m1t, const double* w,
                            const double* l, double mean_l, double* tmp, double* wl,
                            double* w_out, double* l_out, int portable) {
  const size_t size = (size_t)n * n;
  const double tiny = 1e-300;
  for (size_t at = 0; at < size; at++) wl[at] = w[at] * l[at];
  product(n, m0, w, tmp, portable);
  product(n, tmp, m1t, w_out, portable);
  product(n, m0, wl, tmp, portable);
  product(n, tmp, m1t, wl, portable);
  const double total = 0.0 + pairwise_sum(w_out, (long)size);
  if (!(total > 0.0 && isfinite(total))) return total;
  for (size_t at = 0; at < size; at++) {
    const double x = w_out[at];
    l_out[at] = x > tiny ? wl[at] / x : mean_l;
    w_out[at] = x / total;
  }
  return total;
}

/*
  numpy.interp(x, xp, fp, right=right) over n_x points (left fp[0]) on a table of n >= 2
  strictly increasing xp (a response table, evenly spaced: the index is guessed from the
  spacing, then moved to the j with xp[j] <= x < xp[j + 1] that numpy's search finds), with
  numpy's arithmetic: fp[j] where x is xp[j] or the last, else slope (x - xp[j]) + fp[j],
  slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) (the other end where that is nan, fp[j]
  where both are and fp[j] = fp[j + 1]); nan for nan.
*/
/* numpy.interp's value at v (not nan, within [xp[0], xp[n - 1]]) on the table: the index
   guessed from the spacing `per`, then moved to the j with xp[j] <= v < xp[j + 1]; slope the
   table's (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) per node where given (the same bits as
   made here), else made here. */
static inline double interp_within(double v, long n, const double* xp, const double* fp,
                                   double per, const double* slopes) {
  double guess = (v - xp[0]) * per;
  long j = guess < (double)(n - 1) ? (long)guess : n - 1;
  while (j > 0 && xp[j] > v) j--;
  while (j < n - 1 && xp[j + 1] <= v) j++;
  if (j == n - 1 || xp[j] == v) return fp[j];
  const double slope = slopes != NULL ? slopes[j] : (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
  double r = slope * (v - xp[j]) + fp[j];
  if (isnan(r)) {
    r = slope * (v - xp[j + 1]) + fp[j + 1];
    if (isnan(r) && fp[j] == fp[j + 1]) r = fp[j];
  }
  return r;
}

void uwoc_belief_table_interp(long n_x, const double* x, long n, const double* xp,
                              const double* fp, double right, double* out) {
  const double per = (double)(n - 1) / (xp[n - 1] - xp[0]);
  for (long i = 0; i < n_x; i++) {
    const double v = x[i];
    if (isnan(v)) {
      out[i] = v;
      continue;
    }
    if (v < xp[0]) {
      out[i] = fp[0];
      continue;
    }
    if (v > xp[n - 1]) {
      out[i] = right;
      continue;
    }
    out[i] = interp_within(v, n, xp, fp, per, NULL);
  }
}

/* np.maximum(a, b) for a b that is not nan, as numpy's vector loop takes it: a where a is nan
   or greater, else b (b for a = -0.0, b = 0.0). */
static inline double np_maximum(double a, double b) { return isnan(a) || a > b ? a : b; }

/* A response table as the moving fit looks it up: numpy.interp's value at theta (its
   ends, nan for nan), the slopes per node made once. */
typedef struct {
  long n;
  const double *xp, *fp, *slopes;
  double per, right;
} fit_table;

static inline double fit_table_at(const fit_table* t, double theta) {
  if (isnan(theta)) return theta;
  if (theta < t->xp[0]) return t->fp[0];
  if (theta > t->xp[t->n - 1]) return t->right;
  return interp_within(theta, t->n, t->xp, t->fp, t->per, t->slopes);
}

/* One run of `count` grid points of the moving fit (uwoc_belief_moving_scores): at point i
   and sample j the squared angle a[j * sa + i] (+ b[j * sb] where b is given), the response
   g_j at its root, x1 and the score as documented there (+ qs + qv[i], qs first where b is
   given, qv[i] alone otherwise, where qv is given), written to x1_out[i], score_out[i]. */
static void moving_run_scalar(long count, int j_count, const double* a, long sa,
                              const double* b, long sb, const double* v, const double* w,
                              const double* wv, const fit_table* t, double qs,
                              const double* qv, double* gbuf, double* x1_out,
                              double* score_out) {
  for (long i = 0; i < count; i++) {
    double s1 = 0.0, s2 = 0.0;
    for (int j = 0; j < j_count; j++) {
      double sq = a[j * sa + i];
      if (b != NULL) sq = b[j * sb] + sq;
      const double g = fit_table_at(t, sqrt(sq));
      gbuf[j] = g;
      s1 += wv[j] * g;
      s2 += w[j] * g * g;
    }
    const double x1 = np_maximum(s1 / np_maximum(s2, 1e-300), 0.0);
    double score = 0.0;
    for (int j = 0; j < j_count; j++) {
      const double d = v[j] - x1 * gbuf[j];
      score += w[j] * (d * d);
    }
    if (qv != NULL) score = score + (b != NULL ? qs + qv[i] : qv[i]);
    x1_out[i] = x1;
    score_out[i] = score;
  }
}

#if HAS_VECTOR
/* np_maximum over four lanes: maxpd (a > b ? a : b), a where a is nan. */
VECTOR_TARGET static inline __m256d np_maximum_v(__m256d a, __m256d b) {
  return _mm256_blendv_pd(_mm256_max_pd(a, b), a, _mm256_cmp_pd(a, a, _CMP_UNORD_Q));
}

/* moving_run_scalar four points at a time (the scalar code's operations per lane, each sum
   in sample order): the node found from the spacing, checked against the table (gathers),
   and any lane whose guess is not the node, or whose angle is below the table, nan or at
   its last node, taken by fit_table_at; the rest as moving_run_scalar. gbuf holds 4 J. */
VECTOR_TARGET static void moving_run_vector(long count, int j_count, const double* a, long sa,
                                            const double* b, long sb, const double* v,
                                            const double* w, const double* wv,
                                            const fit_table* t, double qs, const double* qv,
                                            double* gbuf, double* x1_out,
                                            double* score_out) {
  const __m256d lo = _mm256_set1_pd(t->xp[0]), hi = _mm256_set1_pd(t->xp[t->n - 1]);
  const __m256d per = _mm256_set1_pd(t->per), last = _mm256_set1_pd((double)(t->n - 1));
  const __m256d right = _mm256_set1_pd(t->right), zero = _mm256_setzero_pd();
  const __m256d tiny = _mm256_set1_pd(1e-300);
  long i = 0;
  for (; i + 4 <= count; i += 4) {
    __m256d s1 = zero, s2 = zero;
    for (int j = 0; j < j_count; j++) {
      __m256d sq = _mm256_loadu_pd(a + j * sa + i);
      if (b != NULL) sq = _mm256_add_pd(_mm256_set1_pd(b[j * sb]), sq);
      const __m256d theta = _mm256_sqrt_pd(sq);
      const __m256d guess = _mm256_mul_pd(_mm256_sub_pd(theta, lo), per);
      const __m256d beyond = _mm256_cmp_pd(theta, hi, _CMP_GT_OQ);
      /* within: lo <= theta and guess < n - 1 (false for nan) */
      const __m256d within = _mm256_and_pd(_mm256_cmp_pd(theta, lo, _CMP_GE_OQ),
                                           _mm256_cmp_pd(guess, last, _CMP_LT_OQ));
      const __m128i at = _mm256_cvttpd_epi32(_mm256_and_pd(guess, within));
      const __m256d x0 = _mm256_i32gather_pd(t->xp, at, 8);
      const __m256d x1n = _mm256_i32gather_pd(t->xp + 1, at, 8);
      const __m256d f0 = _mm256_i32gather_pd(t->fp, at, 8);
      const __m256d slope = _mm256_i32gather_pd(t->slopes, at, 8);
      __m256d r = _mm256_add_pd(_mm256_mul_pd(slope, _mm256_sub_pd(theta, x0)), f0);
      r = _mm256_blendv_pd(r, f0, _mm256_cmp_pd(theta, x0, _CMP_EQ_OQ));
      /* the node right (x0 <= theta < x1n) and r not nan, within; or beyond the table */
      const __m256d good = _mm256_and_pd(
          _mm256_and_pd(within, _mm256_cmp_pd(r, r, _CMP_ORD_Q)),
          _mm256_and_pd(_mm256_cmp_pd(x0, theta, _CMP_LE_OQ),
                        _mm256_cmp_pd(theta, x1n, _CMP_LT_OQ)));
      __m256d g = _mm256_blendv_pd(r, right, beyond);
      const int bad = ~_mm256_movemask_pd(_mm256_or_pd(good, beyond)) & 15;
      _mm256_storeu_pd(gbuf + 4 * j, g);
      if (bad) {
        double th[4];
        _mm256_storeu_pd(th, theta);
        for (int k = 0; k < 4; k++)
          if (bad & (1 << k)) gbuf[4 * j + k] = fit_table_at(t, th[k]);
        g = _mm256_loadu_pd(gbuf + 4 * j);
      }
      s1 = _mm256_add_pd(s1, _mm256_mul_pd(_mm256_set1_pd(wv[j]), g));
      const __m256d wj = _mm256_set1_pd(w[j]);
      s2 = _mm256_add_pd(s2, _mm256_mul_pd(_mm256_mul_pd(wj, g), g));
    }
    const __m256d x1 = np_maximum_v(_mm256_div_pd(s1, np_maximum_v(s2, tiny)), zero);
    __m256d score = zero;
    for (int j = 0; j < j_count; j++) {
      const __m256d d = _mm256_sub_pd(_mm256_set1_pd(v[j]),
                                      _mm256_mul_pd(x1, _mm256_loadu_pd(gbuf + 4 * j)));
      score = _mm256_add_pd(score, _mm256_mul_pd(_mm256_set1_pd(w[j]), _mm256_mul_pd(d, d)));
    }
    if (qv != NULL) {
      const __m256d q = _mm256_loadu_pd(qv + i);
      score = _mm256_add_pd(score, b != NULL ? _mm256_add_pd(_mm256_set1_pd(qs), q) : q);
    }
    _mm256_storeu_pd(x1_out + i, x1);
    _mm256_storeu_pd(score_out + i, score);
  }
  if (i < count)
    moving_run_scalar(count - i, j_count, a + i, sa, b, sb, v, w, wv, t, qs,
                      qv != NULL ? qv + i : NULL, gbuf, x1_out + i, score_out + i);
}
#endif

/*
  The moving first-light fit's scores (supervisor.py's _moving_scores, its `scored` and the
  quadrant's terms added) over the grid of (rate, point) per axis: sq0 (J, r0, n) and, on two
  axes, sq1 (J, r1, n) the squares of each axis's detector angle off the transmitter per
  sample j, rate and point. At each grid point (i, p0) on one axis, (i, p0, k, p1) on two
  (row-major, as x1 and score are written): the angle theta_j = sqrt(sq0[j, i, p0] (+ sq1[j,
  k, p1])), g_j = numpy.interp(theta_j) on the response table (xp, fp, n_table entries;
  `right` beyond its end), x1 = max(sum_j wv_j g_j / max(sum_j (w_j g_j) g_j, 1e-300), 0)
  and score = sum_j w_j (v_j - x1 g_j)^2, each sum in sample order onto 0.0 (numpy's sum over
  the first axis of a (J, P) array: row after row), plus qt0[i, p0] (+ qt1[k, p1], the two
  added first) where qt0 is given. Four points at a time where the vector kernels run (the
  same bits). gbuf holds 4 J doubles, slopes n_table - 1 (scratch).
*/
void uwoc_belief_moving_scores(int n_axes, int j_count, int r0, int r1, int n,
                               const double* sq0, const double* sq1, const double* v,
                               const double* w, const double* wv, long n_table,
                               const double* xp, const double* fp, double right,
                               const double* qt0, const double* qt1, double* gbuf,
                               double* slopes, double* x1_out, double* score_out) {
  for (long k = 0; k + 1 < n_table; k++) slopes[k] = (fp[k + 1] - fp[k]) / (xp[k + 1] - xp[k]);
  const fit_table t = {n_table, xp, fp, slopes,
                       (double)(n_table - 1) / (xp[n_table - 1] - xp[0]), right};
  void (*run)(long, int, const double*, long, const double*, long, const double*,
              const double*, const double*, const fit_table*, double, const double*, double*,
              double*, double*) = moving_run_scalar;
#if HAS_VECTOR
  if (uwoc_belief_vector(-1)) run = moving_run_vector;
#endif
  const long stride0 = (long)r0 * n, stride1 = (long)r1 * n;
  if (n_axes == 1) {
    run(stride0, j_count, sq0, stride0, NULL, 0, v, w, wv, &t, 0.0, qt0, gbuf, x1_out,
        score_out);
    return;
  }
  for (long ip = 0; ip < stride0; ip++) /* (rate, point) of the pan: a run over the tilt's */
    run(stride1, j_count, sq1, stride1, sq0 + ip, stride0, v, w, wv, &t,
        qt0 != NULL ? qt0[ip] : 0.0, qt1, gbuf, x1_out + ip * stride1,
        score_out + ip * stride1);
}

/*
  The sway fit's tables (sway.py's _solve, tabled): the columns index[0..n) of a row-major
  table of `rows` rows of `width` into out (rows x n, row-major): ndarray.take(index,
  axis=1)'s copy, the same numbers where they are laid out.
*/
void uwoc_belief_gather_columns(long rows, long width, const double* table, long n,
                                const int64_t* index, double* out) {
  for (long r = 0; r < rows; r++) {
    const double* row = table + r * width;
    double* to = out + r * n;
    for (long i = 0; i < n; i++) to[i] = row[index[i]];
  }
}

/* Two doubles a lane pair (GCC's and Clang's vector extension: SSE2 on x86-64, scalar code
   elsewhere): each lane's addition the same IEEE addition as a double's. Other compilers
   take the columns one at a time. */
#if defined(__GNUC__)
typedef double uwoc_pair __attribute__((vector_size(16)));

static uwoc_pair pair_at(const double* x) {
  uwoc_pair v;
  memcpy(&v, x, sizeof(v));
  return v;
}
#endif

/*
  The sums down the rows index[0..n) (n >= 1) of a row-major table of `cols` columns, each
  column's added row after row from the first (numpy's sum over axis 0 of table[index]: the
  first row, then each next added), into sums (cols); and the first `head` columns of each of
  those rows into heads (n x head, row-major), the part of table[index] the fit multiplies.
  Eight columns at a time kept in registers down the rows (each column's additions in the
  same order: the same bits as one column at a time).
*/
void uwoc_belief_row_sums(long cols, const double* table, long n, const int64_t* index,
                          double* sums, long head, double* heads) {
  long c = 0;
#if defined(__GNUC__)
  for (; c + 8 <= cols; c += 8) {
    const double* first = table + index[0] * cols + c;
    uwoc_pair a0 = pair_at(first), a1 = pair_at(first + 2), a2 = pair_at(first + 4),
              a3 = pair_at(first + 6);
    for (long i = 1; i < n; i++) {
      const double* row = table + index[i] * cols + c;
      a0 += pair_at(row);
      a1 += pair_at(row + 2);
      a2 += pair_at(row + 4);
      a3 += pair_at(row + 6);
    }
    memcpy(sums + c, &a0, sizeof(a0));
    memcpy(sums + c + 2, &a1, sizeof(a1));
    memcpy(sums + c + 4, &a2, sizeof(a2));
    memcpy(sums + c + 6, &a3, sizeof(a3));
  }
#endif
  for (; c < cols; c++) {
    double total = table[index[0] * cols + c];
    for (long i = 1; i < n; i++) total += table[index[i] * cols + c];
    sums[c] = total;
  }
  for (long i = 0; i < n; i++)
    memcpy(heads + i * head, table + index[i] * cols, (size_t)head * sizeof(double));
}

/* The sway fit's normal equations solved (tracking/sway.py's _solve): for each of t periods
   the 3 x 3 matrix [[n, s0, s1], [s0, s2, s4], [s1, s4, s3]] (s_i = sums[i * t + p]) and its
   k right-hand sides (rhs, t x 3 x k, row-major as numpy lays (t, 3, k) out) solved into
   coef (the same layout), with the operations numpy's np.linalg.solve makes through
   OpenBLAS's dgesv (0.3.x, its Haswell kernels): getf2's left-looking LU with partial
   pivoting (the pivot idamax's first largest |.|, the column below it scaled by the
   pivot's reciprocal), then getrs: the rows swapped, and for one right-hand side trsv's
   substitutions (axpy updates, a division by each diagonal), for more trsm's (the blocks
   the kernels solve: row 2 by gemm's one sum, a multiplication by each diagonal's
   reciprocal). No fused multiply-add but the gemm kernel's one (fma(), the file being built
   with -ffp-contract=off): the bits
   numpy gives on this build, held to np.linalg.solve by tests/test_sway.py. Returns 0,
   or 1 where a matrix has an entry that is not finite or a pivot under 1e-300 in magnitude
   (coef then not all written: the caller takes numpy's solve, which raises or handles it). */
int uwoc_belief_solve_normal(long t, long k, double n, const double* sums, const double* rhs,
                             double* coef) {
  for (long p = 0; p < t; p++) {
    const double s0 = sums[p], s1 = sums[t + p], s2 = sums[2 * t + p],
                 s3 = sums[3 * t + p], s4 = sums[4 * t + p];
    double a[3][3] = {{n, s0, s1}, {s0, s2, s4}, {s1, s4, s3}};
    int piv[3];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        if (!isfinite(a[i][j])) return 1;
    /* getf2, column after column. */
    for (int j = 0; j < 3; j++) {
      double b[3] = {a[0][j], a[1][j], a[2][j]};
      for (int i = 0; i < j; i++) {
        const int ip = piv[i];
        if (ip != i) {
          const double x = b[i];
          b[i] = b[ip];
          b[ip] = x;
        }
      }
      if (j == 2) b[1] = b[1] - a[1][0] * b[0];  /* the unit lower triangle's dot */
      for (int r = j; r < 3 && j > 0; r++) {  /* gemv: b[j:] -= A[j:, :j] b[:j] */
        double s = 0.0;
        for (int c = 0; c < j; c++) s = s + a[r][c] * b[c];
        b[r] = b[r] - s;
      }
      int jp = j;
      double best = fabs(b[j]);
      for (int r = j + 1; r < 3; r++)
        if (fabs(b[r]) > best) {
          best = fabs(b[r]);
          jp = r;
        }
      piv[j] = jp;
      for (int i = 0; i < 3; i++) a[i][j] = b[i];
      if (!(best >= 1e-300)) return 1;
      if (jp != j)
        for (int c = 0; c <= j; c++) {
          const double x = a[j][c];
          a[j][c] = a[jp][c];
          a[jp][c] = x;
        }
      const double inv = 1.0 / b[jp];
      for (int r = j + 1; r < 3; r++) a[r][j] = a[r][j] * inv;
    }
    const double inv0 = 1.0 / a[0][0], inv1 = 1.0 / a[1][1], inv2 = 1.0 / a[2][2];
    for (long c = 0; c < k; c++) {
      const double* in = rhs + p * 3 * k + c;
      double x[3] = {in[0], in[k], in[2 * k]};
      for (int i = 0; i < 3; i++)
        if (piv[i] != i) {
          const double v = x[i];
          x[i] = x[piv[i]];
          x[piv[i]] = v;
        }
      double y0, y1, y2;
      if (k == 1) {  /* trsv: the unit lower, then the upper by divisions */
        double x1 = x[1] + (-x[0]) * a[1][0];
        double x2 = x[2] + (-x[0]) * a[2][0];
        x2 = x2 + (-x1) * a[2][1];
        y2 = x2 / a[2][2];
        double x0 = x[0] + (-y2) * a[0][2];
        x1 = x1 + (-y2) * a[1][2];
        y1 = x1 / a[1][1];
        x0 = x0 + (-y1) * a[0][1];
        y0 = x0 / a[0][0];
      } else {  /* trsm: rows 0-1 solved, row 2 by the gemm's sum; back by reciprocals */
        const double x0 = x[0];
        const double x1 = x[1] - x0 * a[1][0];
        const double x2 = x[2] - fma(a[2][1], x1, a[2][0] * x0);  /* the kernel's FMA */
        y2 = x2 * inv2;
        const double c0 = x0 - a[0][2] * y2, c1 = x1 - a[1][2] * y2;
        y1 = c1 * inv1;
        y0 = (c0 - y1 * a[0][1]) * inv0;
      }
      double* out = coef + p * 3 * k + c;
      out[0] = y0;
      out[k] = y1;
      out[2 * k] = y2;
    }
  }
  return 0;
}
