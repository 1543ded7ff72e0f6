/*
  belief.c's functions as belief_module.c calls them: the one list of their declarations,
  included by both (the compiler checks each definition against it). belief.c documents the
  arguments. Plain C99.
*/
#ifndef UWOC_BELIEF_H
#define UWOC_BELIEF_H

#include <stdint.h>

void uwoc_belief_update(int n_axes, int n, const double* log_table, long table_n,
                        double per_theta, double base0, double base1, const double* hu0,
                        const double* hu1, const double* w, double* l, double* post,
                        double* log_g, int dark, int init_l, double log_v, double s,
                        const double* q_theta, const double* q_values,
                        long q_n, double qpd0, double qpd1, double var_q, double* lq,
                        double outlier, double p_l, int predictive, double inv_sd0,
                        double* z_pred, double* out, const double* widen_table,
                        double* widen);
double uwoc_belief_ndtr(double a);
double uwoc_belief_ndtri(double y0);
void uwoc_belief_ndtr_into(long n, const double* x, double* out);
void uwoc_belief_exp_into(long n, const double* x, double* out);
int uwoc_belief_exp_replica(void);
int uwoc_belief_vector(int on);
void uwoc_belief_moments(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, const double* log_g, double* out);
void uwoc_belief_qpd_terms(int n, double base, const double* hu, const double* theta,
                           const double* values, long table_n, double qpd, double var_q,
                           double* out);
void uwoc_belief_in_view(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, double a0, double a1, double b0, double b1,
                         const double* table, long table_n, double per2, double* out);
void uwoc_belief_turn_sums(int n, const double* j, const double* l, const double* p,
                           const double* q, double* out);
void uwoc_belief_interpolation(int n_new, const double* new_nodes, int n_old, double old0,
                               double old1, double* m);
void uwoc_belief_kernel(int n, const double* e, double* k);
void uwoc_belief_diffuse(int n, const double* k0, const double* k1, const double* w,
                         double* tmp, double* out, int portable);
void uwoc_belief_view_cosines(int n_axes, int n, double big_r, double a, double* out);
void uwoc_belief_view_table(int n_axes, int n, double big_r, double a, double* scratch,
                            double* out);
void uwoc_belief_widen_table(long n, const double* lg, long h, double cap2, double* out);
double uwoc_belief_resample(int n, const double* m0, const double* m1t, const double* w,
                            const double* l, double mean_l, double* tmp, double* wl,
                            double* w_out, double* l_out, int portable);
void uwoc_belief_table_interp(long n_x, const double* x, long n, const double* xp,
                              const double* fp, double right, double* out);
void uwoc_belief_moving_scores(int n_axes, int j_count, int r0, int r1, int n,
                               const double* sq0, const double* sq1, const double* v,
                               const double* w, const double* wv, long n_table,
                               const double* xp, const double* fp, double right,
                               const double* qt0, const double* qt1, double* gbuf,
                               double* slopes, double* x1_out, double* score_out);
int uwoc_belief_layout(void);

/* The sway fit's gathers, sums and normal equations (belief.c). */
int uwoc_belief_solve_normal(long t, long k, double n, const double* sums, const double* rhs,
                             double* coef);
void uwoc_belief_gather_columns(long rows, long width, const double* table, long n,
                                const int64_t* index, double* out);
void uwoc_belief_row_sums(long cols, const double* table, long n, const int64_t* index,
                          double* sums, long head, double* heads);

#endif
