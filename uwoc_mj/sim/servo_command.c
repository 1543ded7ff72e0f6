/*
  The servo command stage's per-tick arithmetic (sim/servo_command.py, ServoCommand.plan with
  observe, _pair, _goal and Servo.units / reported_rate): the same operations in the same
  order as the Python reference, so the Goal Velocities and the state are its own bit for bit
  (tests/test_tick_native.py). Built with -ffp-contract=off (no fused multiply-adds); the
  squares of _pair's residuals are pow(x, 2), as Python's ``x ** 2`` computes them.

  p: the stage's numbers (UWOC_SERVO_* below); coef: 17 per axis (ServoCommand._coef);
  state: 4 per axis (the angle's interval lo, hi, the lag, the model's rate), updated in
  place; out: 2 per axis (c_1, c_2). Returns 0, or 1 when a rounding met a non-finite value
  (Python's math.floor raises there: the caller computes that tick in Python).
*/
#include <math.h>

#define UWOC_SERVO_LAYOUT 1

enum {
  UWOC_SERVO_HALF_COUNT, UWOC_SERVO_HALF_UNIT, UWOC_SERVO_QUANTISED, UWOC_SERVO_UNIT_RAD_S,
  UWOC_SERVO_MAX_UNITS, UWOC_SERVO_PERIOD_S, UWOC_SERVO_UNIT_DEG, UWOC_SERVO_RATE_LIMIT,
  UWOC_SERVO_N_PARAMS
};

int uwoc_servo_layout(void) { return UWOC_SERVO_LAYOUT; }
int uwoc_servo_n_params(void) { return UWOC_SERVO_N_PARAMS; }

/* Python's min(a, b) and max(a, b): the first unless the second is strictly beyond it. */
static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

/* A non-constant exponent keeps the compiler from turning pow(x, 2) into x * x. */
static volatile double two = 2.0;

/* Servo.units: the whole units for a wanted rate (deg per period), halves away from zero. */
static double units(const double* p, double wanted_deg) {
  const double x = wanted_deg / p[UWOC_SERVO_UNIT_DEG];
  const double size = fabs(x);
  double n;
  if (size >= p[UWOC_SERVO_MAX_UNITS]) {
    n = p[UWOC_SERVO_MAX_UNITS];
  } else if (size >= 0.0) {
    n = trunc(size);
    if (size - n >= 0.5) n += 1.0;
  } else {
    return x;  /* nan */
  }
  return (x >= 0.0 || n == 0.0) ? n : -n;
}

/* Servo.units with the servo's unit (deg per period) and most units given. */
double uwoc_servo_units(double unit_deg, double max_units, double wanted_deg) {
  double p[UWOC_SERVO_N_PARAMS] = {0.0};
  p[UWOC_SERVO_UNIT_DEG] = unit_deg;
  p[UWOC_SERVO_MAX_UNITS] = max_units;
  return units(p, wanted_deg);
}

/* ServoCommand._goal. */
static double goal(const double* p, double c) {
  if (p[UWOC_SERVO_QUANTISED] != 0.0)
    return units(p, c * p[UWOC_SERVO_PERIOD_S] * (180.0 / M_PI)) * p[UWOC_SERVO_UNIT_RAD_S];
  const double limit = p[UWOC_SERVO_RATE_LIMIT];
  return fabs(c) <= limit ? c : copysign(limit, c);
}

/* Servo.reported_rate. */
static double reported_rate(const double* p, double rate) {
  const double u = p[UWOC_SERVO_UNIT_RAD_S];
  return (u != 0.0 && isfinite(rate)) ? floor(rate / u + 0.5) * u : rate;
}

/* ServoCommand.observe's rate (the interval and the lag updated in s). */
static double observe(const double* p, double* s, double encoder_rad, double joint_rad_s) {
  const double hc = p[UWOC_SERVO_HALF_COUNT], hu = p[UWOC_SERVO_HALF_UNIT];
  double lo = s[0], hi = s[1];
  const double m_lo = encoder_rad - hc, m_hi = encoder_rad + hc;
  if (hi < m_lo || lo > m_hi) {
    const double shift = hi < m_lo ? m_lo - hi : m_hi - lo;
    s[2] -= shift;
    lo = lo + shift;
    hi = hi + shift;
  }
  lo = py_max(lo, m_lo);
  hi = py_min(hi, m_hi);
  s[0] = lo;
  s[1] = hi;
  const double reported = reported_rate(p, joint_rad_s);
  double v = s[3];
  v = v != v ? reported : py_min(py_max(v, reported - hu), reported + hu);
  return v;
}

/* One whole-unit candidate of c_1: floor or ceil of exact / unit, clipped; 1 if not finite. */
static int whole(const double* p, double q, int up, double* out) {
  if (!isfinite(q)) return 1;
  const double most = p[UWOC_SERVO_MAX_UNITS];
  /* + 0.0: Python's math.floor and math.ceil return ints, which have no negative zero. */
  const double n = (up ? ceil(q) : floor(q)) + 0.0;
  *out = py_min(py_max(n, -most), most) * p[UWOC_SERVO_UNIT_RAD_S];
  return 0;
}

/* ServoCommand._pair: (c_1, c_2, dq_left, v_left) into r4. */
static int pair(const double* p, const double* k, double r, double v, double e, double* r4) {
  const double w_r = k[0], f_v = k[1], f_e = k[2], dq_v = k[3], dq_e = k[4], dq_1 = k[5],
               dq_2 = k[6], v_v = k[7], v_e = k[8], v_1 = k[9], v_2 = k[10];
  const double ls_dq = k[15], ls_v = k[16];
  const double exact = w_r * r - f_v * v - f_e * e;
  const double dq_state = dq_v * v + dq_e * e, v_state = v_v * v + v_e * e;
  if (p[UWOC_SERVO_QUANTISED] == 0.0) {
    const double c1 = goal(p, exact);
    const double dq_left = r - (dq_state + dq_1 * c1);
    const double v_left = r - (v_state + v_1 * c1);
    r4[0] = c1;
    r4[1] = goal(p, ls_dq * dq_left + ls_v * v_left);
    r4[2] = dq_left;
    r4[3] = v_left;
    return 0;
  }
  const double unit = p[UWOC_SERVO_UNIT_RAD_S];
  double c1, up;
  if (whole(p, exact / unit, 0, &c1)) return 1;
  const double dq_left = r - (dq_state + dq_1 * c1);
  const double v_left = r - (v_state + v_1 * c1);
  const double c2 = goal(p, ls_dq * dq_left + ls_v * v_left);
  if (whole(p, exact / unit, 1, &up)) return 1;
  const double dq_up = r - (dq_state + dq_1 * up);
  const double v_up = r - (v_state + v_1 * up);
  const double c2_up = goal(p, ls_dq * dq_up + ls_v * v_up);
  if (pow(dq_up - dq_2 * c2_up, two) + pow(v_up - v_2 * c2_up, two) <
      pow(dq_left - dq_2 * c2, two) + pow(v_left - v_2 * c2, two)) {
    r4[0] = up; r4[1] = c2_up; r4[2] = dq_up; r4[3] = v_up;
  } else {
    r4[0] = c1; r4[1] = c2; r4[2] = dq_left; r4[3] = v_left;
  }
  return 0;
}

int uwoc_servo_plan(const double* p, const double* coef, double* state, int n_axes,
                    const double* rate_rad_s, const double* encoder_rad,
                    const double* joint_rad_s, double* out) {
  const double period = p[UWOC_SERVO_PERIOD_S];
  double saved[4 * 2];
  if (n_axes > 2) return 1;
  for (int i = 0; i < 4 * n_axes; i++) saved[i] = state[i];
  for (int a = 0; a < n_axes; a++) {
    const double* k = coef + 17 * a;
    double* s = state + 4 * a;
    const double r = rate_rad_s[a];
    const double v = observe(p, s, encoder_rad[a], joint_rad_s[a]);
    const double e = s[2];
    double r4[4];
    if (pair(p, k, r, v, e, r4)) {
      for (int i = 0; i < 4 * n_axes; i++) state[i] = saved[i];  /* as if never called */
      return 1;
    }
    const double c1 = r4[0], c2 = r4[1], dq_left = r4[2], v_left = r4[3];
    out[2 * a] = c1;
    out[2 * a + 1] = c2;
    const double dq = period * (r - dq_left + k[6] * c2);
    s[0] = s[0] + dq;
    s[1] = s[1] + dq;
    s[3] = r - v_left + k[10] * c2;
    s[2] = k[11] * v + k[12] * e + k[13] * c1 + k[14] * c2;
  }
  return 0;
}
