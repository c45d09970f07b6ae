/* Fixed-step RK4 integrator of the dynamic iPAM model, many runs at once.
 *
 * Our own formulation (docs/DYNAMIC_MODEL.md). State per run: extension x [m],
 * velocity v [m/s], gas mass m [kg]. Gas pressure follows the polytropic law
 * p = p_ref (rho / rho_ref)^n referenced to the primed state at ambient
 * temperature, so the trapped-air spring (compression when the tube contracts
 * faster than the exhaust empties it) needs no special case. The exhaust is the
 * isentropic nozzle law through the run's effective area, choked below the
 * critical ratio, with a linear (laminar-like) branch very close to equal
 * pressures so an explicit step stays stable. Compiled at run time by
 * host/models/dynamic/integrate.py; all inputs are SI doubles.
 */
#include <math.h>
#include <stddef.h>

#define NP 24 /* per-run parameters, see integrate.py RUN_FIELDS */

typedef struct {
    double a_bore, l0, v_dead, n_poly, visc, coulomb, coulomb_v, k_buckle;
    double p_atm, r_gas, t_amb, gamma, crit, lin_ratio, psi_lin, grav, ratio;
    double ex_min, ex_step; int ex_n; const double *ex_force;
    double x_fold, k_contact, c_contact, psi_crit;
    double c_buckled; /* viscous loss of the wall while folded past rest length, N s/m */
} Glob;

#define CONTACT_SUBSTEPS 8 /* RK4 substeps of a step that may reach the fold contact */
#define CONTACT_RAMP_M 0.3e-3 /* penetration over which the contact's damping ramps in */

static double psi(const Glob *g, double r) {
    if (r <= g->crit && g->psi_crit > 0) return g->psi_crit;
    if (r < g->crit) r = g->crit;
    if (r > g->lin_ratio) return g->psi_lin * (1.0 - r) / (1.0 - g->lin_ratio);
    double a = pow(r, 2.0 / g->gamma) - pow(r, (g->gamma + 1.0) / g->gamma);
    if (a < 0) a = 0;
    return sqrt(2.0 * g->gamma / (g->gamma - 1.0) * a);
}

/* Elastic force of the static curve, linear interpolation in a table; below the
 * table (past rest length) the buckled stiffness, above it linear extrapolation. */
static double f_elastic(const Glob *g, double x, double kscale) {
    double u = (x - g->ex_min) / g->ex_step;
    double contact = x < g->x_fold ? g->k_contact * (x - g->x_fold) : 0.0;
    if (u < 0) return kscale * (g->ex_force[0] + g->k_buckle * (x - g->ex_min)) + contact;
    /* beyond the last segment the table is extrapolated. The comparison comes before
     * the cast: a diverging step hands in a huge or NaN x, and (int) of those is
     * undefined (it read far outside the table); NaN takes the last segment and
     * propagates to the caller's finiteness check. ex_n >= 2 (integrate.py). */
    int last = g->ex_n - 2;
    int i = (u < (double)last) ? (int)u : last;
    double w = u - i;
    return kscale * (g->ex_force[i] * (1 - w) + g->ex_force[i + 1] * w) + contact;
}

typedef struct { double dx, dv, dm; } D;

/* rp: x0 p0_abs area series_area leak_per_pa t_delay t_open kscale m_att m_free
 *     load_att load_free payload_flag rho_ref ... */
static D deriv(const Glob *g, const double *rp, double t, double x, double v, double m,
               int attached, double *accel) {
    D d;
    double vol = g->a_bore * (g->l0 + x) + g->v_dead;
    if (vol < 1e-9) vol = 1e-9;
    double rho = m / vol;
    double p_ref = rp[1], rho_ref = rp[13];
    double p = p_ref * pow(rho / rho_ref, g->n_poly);
    double temp = p / (rho * g->r_gas);
    /* exhaust area: device (+ pressure-proportional leak) in series with the rest */
    double open = 0.0;
    double te = t - rp[5];
    if (te > 0) open = (rp[6] > 0) ? fmin(te / rp[6], 1.0) : 1.0;
    double pg = p - g->p_atm; if (pg < 0) pg = 0;
    double a_dev = rp[2] + rp[4] * pg;
    double a_eff = a_dev;
    if (rp[3] > 0) a_eff = 1.0 / sqrt(1.0 / (a_dev * a_dev) + 1.0 / (rp[3] * rp[3]));
    a_eff *= open;
    double mdot = 0.0;
    if (p > g->p_atm) mdot = a_eff * p * psi(g, g->p_atm / p) / sqrt(g->r_gas * temp);
    else if (p < g->p_atm) mdot = -a_eff * g->p_atm * psi(g, p / g->p_atm) / sqrt(g->r_gas * g->t_amb);
    double mass = attached ? rp[8] : rp[9];
    double load = attached ? rp[10] : rp[11];
    double fric = g->visc * v + g->coulomb * tanh(v / g->coulomb_v);
    /* the folded stack is lossy; the damping ramps in over the first CONTACT_RAMP_M
     * of penetration, so the force stays continuous where the contact begins */
    if (x < g->x_fold) fric += g->c_contact * fmin((g->x_fold - x) / CONTACT_RAMP_M, 1.0) * v;
    /* the wall creases and its layers rub while it folds past rest length: a viscous
     * loss there, ramped in over the first CONTACT_RAMP_M of folding like the contact's */
    if (x < 0 && g->c_buckled > 0) fric += g->c_buckled * fmin(-x / CONTACT_RAMP_M, 1.0) * v;
    double force = (p - g->p_atm) * g->a_bore - f_elastic(g, x, rp[7]) - fric + load;
    d.dx = v; d.dv = force / mass; d.dm = -mdot;
    if (accel) *accel = d.dv;
    return d;
}

/* Integrates n_runs runs for n_steps of dt; writes x every `stride` steps into
 * x_out[(k) * n_runs + j] (k = 0..n_steps/stride), and launch events into
 * ev[j*4 + 0..3] = separated, x_sep, v_sep_up, x_final. */
int simulate(const double *glob, const double *ex_force, const double *runs, int n_runs,
             double dt, int n_steps, int stride, double *x_out, double *ev) {
    Glob g;
    g.a_bore = glob[0]; g.l0 = glob[1]; g.v_dead = glob[2]; g.n_poly = glob[3];
    g.visc = glob[4]; g.coulomb = glob[5]; g.coulomb_v = glob[6]; g.k_buckle = glob[7];
    g.p_atm = glob[8]; g.r_gas = glob[9]; g.t_amb = glob[10]; g.gamma = glob[11];
    g.crit = glob[12]; g.lin_ratio = glob[13]; g.grav = glob[14]; g.ratio = glob[15];
    g.ex_min = glob[16]; g.ex_step = glob[17]; g.ex_n = (int)glob[18];
    g.ex_force = ex_force;
    g.x_fold = glob[19]; g.k_contact = glob[20]; g.c_contact = glob[21];
    g.c_buckled = glob[22];
    g.psi_lin = 0; g.psi_lin = psi(&g, g.lin_ratio - 1e-12);
    g.psi_crit = -1.0; g.psi_crit = psi(&g, g.crit);
    int n_out = n_steps / stride + 1;
    for (int j = 0; j < n_runs; j++) {
        const double *rp = runs + (long)j * NP;
        double x = rp[0], v = 0.0;
        double vol0 = g.a_bore * (g.l0 + x) + g.v_dead;
        double m = rp[13] * vol0;
        int launch = rp[12] > 0;
        int attached = launch, separated = 0, stopped = 0;
        double x_sep = 0, v_sep = 0, x_final = 0, x_min = x;
        double a_prev = 0, x_prev = x, v_prev = 0;
        int k = 0;
        for (int i = 0; i <= n_steps; i++) {
            double t = i * dt;
            if (i % stride == 0 && k < n_out) { x_out[(long)k * n_runs + j] = x; k++; }
            if (i == n_steps) break;
            if (rp[14] > 0 && t > rp[14]) { /* past this run's last tracked frame */
                for (; k < n_out; k++) x_out[(long)k * n_runs + j] = x;
                break;
            }
            if (launch && stopped) { /* launch done: hold the trace, skip the rest */
                for (; k < n_out; k++) x_out[(long)k * n_runs + j] = x;
                break;
            }
            double a1;
            D k1 = deriv(&g, rp, t, x, v, m, attached, &a1);
            if (attached && g.ratio * a1 > g.grav) {
                /* contact force reached zero within the last step: interpolate the
                 * crossing so the launch height is smooth in the parameters */
                double f = 1.0;
                if (i > 0 && g.ratio * (a1 - a_prev) > 0)
                    f = (g.grav / g.ratio - a_prev) / (a1 - a_prev);
                f = f < 0 ? 0 : (f > 1 ? 1 : f);
                attached = 0; separated = 1;
                x_sep = x_prev + f * (x - x_prev); v_sep = -g.ratio * (v_prev + f * (v - v_prev));
                k1 = deriv(&g, rp, t, x, v, m, attached, NULL);
            }
            a_prev = a1; x_prev = x; v_prev = v;
            /* the contact's force has a kink at the fold limit and a period of a few
             * ms: a step that may reach it (within two steps' travel) is split */
            int n_sub = (x + 2.0 * dt * fabs(v) > g.x_fold - 1e-9 &&
                         x - 2.0 * dt * fabs(v) - 1e-4 < g.x_fold) ? CONTACT_SUBSTEPS : 1;
            double hs = dt / n_sub;
            for (int s = 0; s < n_sub; s++) {
                double ts = t + s * hs;
                if (s > 0) k1 = deriv(&g, rp, ts, x, v, m, attached, NULL);
                double h = 0.5 * hs;
                D k2 = deriv(&g, rp, ts + h, x + h * k1.dx, v + h * k1.dv, m + h * k1.dm, attached, NULL);
                D k3 = deriv(&g, rp, ts + h, x + h * k2.dx, v + h * k2.dv, m + h * k2.dm, attached, NULL);
                D k4 = deriv(&g, rp, ts + hs, x + hs * k3.dx, v + hs * k3.dv, m + hs * k3.dm, attached, NULL);
                double w = hs / 6.0;
                x += w * (k1.dx + 2 * k2.dx + 2 * k3.dx + k4.dx);
                v += w * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
                m += w * (k1.dm + 2 * k2.dm + 2 * k3.dm + k4.dm);
                if (m < 1e-12) m = 1e-12;
            }
            if (!isfinite(x) || !isfinite(v)) return 1;
            if (x < x_min) x_min = x;
            /* a contraction run that has come to rest at atmospheric pressure
             * stays there: hold the trace (saves most of the record at large
             * openings) */
            if (!launch && t > rp[5] + rp[6] + 0.02 && fabs(v) < 1e-4 && fabs(a1) < 0.05 &&
                fabs(rp[1] * pow(m / (g.a_bore * (g.l0 + x) + g.v_dead) / rp[13], g.n_poly)
                     - g.p_atm) < 30.0) {
                for (; k < n_out; k++) x_out[(long)k * n_runs + j] = x;
                break;
            }
            if (separated && !stopped && v >= 0.0) {
                double vp = v_prev + 0.0, xp = x_prev;
                /* x_prev/v_prev hold the state at the start of this step */
                double f = (v - vp) != 0 ? -vp / (v - vp) : 1.0;
                f = f < 0 ? 0 : (f > 1 ? 1 : f);
                x_final = xp + f * (x - xp); stopped = 1;
            }
        }
        if (separated && !stopped) x_final = x_min < x ? x_min : x;
        ev[j * 4 + 0] = separated; ev[j * 4 + 1] = x_sep; ev[j * 4 + 2] = v_sep;
        ev[j * 4 + 3] = x_final;
    }
    return 0;
}
