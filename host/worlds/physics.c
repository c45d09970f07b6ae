/* The foreign worlds' physics: an iPAM launch rig written from first principles,
 * independently of host/bench and host/models (docs/BENCH.md, "Foreign worlds").
 *
 * Compiled at run time by host/worlds/kernel.py (cc -O2, cached by source hash)
 * and called through ctypes. SI doubles throughout. The parameter layouts are
 * declared once, below, as X-macro lists; Python reads the names back
 * (world_fields(), run_fields(), out_fields()) and fills arrays by name, so the
 * two sides cannot disagree on an order.
 *
 * Per run, the state is
 *   x, v            end-cap extension from rest length [m] and its velocity
 *   q1, q2          forces of two Prony (Maxwell) branches of the latex [N]
 *   z               internal-friction (Dahl) state of the latex, -1..1
 *   m_i, U_i        gas mass [kg] and internal energy [J] of each gas node:
 *                   0 = tube bore + end-cap void, 1 = hose (+ valve body when
 *                   there are two nodes), 2 = valve body (three-node worlds),
 *                   3 = muffler (worlds with the exhaust_restriction effect)
 *   vent, pint, aint, tint   integrals kept for checks and for truth.json
 *
 * Gas: every node has p = (gamma-1) U / V and T = U / (m c_v), mass and energy
 * balances with the enthalpy of each flow's upstream gas, the tube node's
 * p dV work, and wall heat exchange h A_w (T_wall - T) with h = still-gas
 * convection plus a Dittus-Boelter forced term of the node's through-flow.
 * Restrictions: isentropic nozzle law (choked below the critical ratio),
 * regularised within a small pressure difference (low-Reynolds flow) so the
 * law has a finite slope; sharp-edged orifices (meters, the gate's opening)
 * carry a discharge coefficient that rises with the pressure difference;
 * the gate's seat leak is a slot whose laminar law (p1^2 - p2^2) g^3 and
 * inertial law are combined as resistances in series. The solenoid valve's
 * exhaust port and the device (gate or orifice meter) are in series with no
 * volume between them: the intermediate pressure is solved (Illinois) so the
 * two compressible flows match.
 *
 * Latex: two-term Ogden law in the fibre-constrained (pure-shear) stretch,
 * Ogden-Roxburgh (Mullins) softening below the largest strain energy the tube
 * has seen, an internal-friction (Dahl) element, part proportional to the
 * elastic force (the rubber) and part constant (the fibre wrap rubbing on the
 * tube), that makes loading and unloading differ, and two Prony branches
 * (quasi-linear viscoelasticity) driven by the primary curve's tangent
 * stiffness, so the dynamic stiffness exceeds the static one. Past rest
 * length: a buckling plateau with the folding wall's viscous loss, then a
 * Hunt-Crossley contact with the housing.
 *
 * Integration: a Rosenbrock (2,3) pair of the Shampine-Reichelt form with a
 * finite-difference Jacobian, adaptive step: the gas network's equalisation
 * modes are much faster than anything a camera sees, so an explicit step
 * would be held to tens of microseconds.
 */
#include <math.h>
#include <string.h>

#define WORLD_FIELDS(X)                                                                     \
    X(P_ATM) X(R_GAS) X(GAMMA) X(GRAVITY) X(CRIT_RATIO) X(T_WALL) X(LOW_DP)                 \
    X(BORE_AREA) X(REST_LENGTH) X(WALL_AREA) X(CAP_VOLUME) X(BORE_DIAMETER)                 \
    X(MU1) X(ALPHA1) X(MU2) X(ALPHA2) X(MULLINS_R) X(MULLINS_M)                             \
    X(HYST_FRACTION) X(HYST_FORCE) X(HYST_LENGTH)                                           \
    X(PRONY_G1) X(PRONY_TAU1) X(PRONY_G2) X(PRONY_TAU2)                                     \
    X(BUCKLE_FORCE) X(BUCKLE_LENGTH) X(BUCKLE_DAMPING) X(CONTACT_K) X(CONTACT_C)            \
    X(CAP_MASS) X(GUIDE_VISCOUS) X(GUIDE_COULOMB) X(GUIDE_STATIC) X(STRIBECK_V)             \
    X(FRICTION_EPS_V)                                                                       \
    X(N_NODES) X(HOSE_VOLUME) X(JOIN1_AREA) X(HOSE_DIAMETER) X(HOSE_WALL_AREA)              \
    X(VALVE_VOLUME) X(JOIN2_AREA) X(VALVE_DIAMETER) X(VALVE_WALL_AREA)                      \
    X(PORT_AREA) X(CD_SLOPE) X(SEAL_AREA) X(VALVE_DEAD) X(VALVE_OPEN)                       \
    X(HEAT_SCALE) X(H_STILL) X(SLOT_LAND) X(SLOT_CD)                                        \
    X(MUFFLER_VOLUME) X(MUFFLER_AREA) X(MUFFLER_WALL_AREA)                                  \
    X(PLATE_MASS) X(PAYLOAD_MASS) X(LEVER_RATIO) X(LEVER_KAPPA) X(LEVER_X_MID)              \
    X(LEVER_SPAN) X(PLATE_VISCOUS) X(PLATE_COULOMB)                                         \
    X(LIFT_F0) X(LIFT_K) X(LIFT_MAX) X(LIFT_CD)                                             \
    X(RTOL) X(H_MAX)

#define RUN_FIELDS(X)                                                                       \
    X(LAUNCH) X(CLAMPED) X(X0) X(Q1) X(Q2) X(Z0) X(P0) X(T0) X(W_MAX) X(DAMAGE)             \
    X(DEVICE_AREA) X(DEVICE_SHARP) X(SLOT_WIDTH) X(SLOT_GAP) X(LIFT_AREA)                   \
    X(VALVE_LATE) X(VALVE_RAMP) X(FOLD_X) X(COULOMB_SCALE) X(TILT) X(T_END)

#define OUT_FIELDS(X)                                                                       \
    X(STATUS) X(N_SAMPLES) X(SEPARATED) X(T_SEP) X(Y_SEP) X(YDOT_SEP) X(Y_FINAL)            \
    X(HEIGHT) X(MASS_START) X(MASS_END) X(VENTED) X(GATE_P_INT) X(LIFT_A_INT)               \
    X(VENT_T_INT) X(T_LAST) X(N_STEPS) X(N_REJECTED)

#define ENUM_W(n) W_##n,
#define ENUM_R(n) R_##n,
#define ENUM_O(n) O_##n,
#define NAME(n) #n ","
enum { WORLD_FIELDS(ENUM_W) W_COUNT };
enum { RUN_FIELDS(ENUM_R) R_COUNT };
enum { OUT_FIELDS(ENUM_O) O_COUNT };
static const char world_names[] = WORLD_FIELDS(NAME);
static const char run_names[] = RUN_FIELDS(NAME);
static const char out_names[] = OUT_FIELDS(NAME);
const char *world_fields(void) { return world_names; }
const char *run_fields(void) { return run_names; }
const char *out_fields(void) { return out_names; }

enum {
    S_X, S_V, S_Q1, S_Q2, S_Z,
    S_M0, S_U0, S_M1, S_U1, S_M2, S_U2, S_MM, S_UM,
    S_VENT, S_PINT, S_AINT, S_TINT,
    NS
};
#define N_GAS 4
#define SAMPLE 4 /* t, x, v, tube gauge pressure */

/* ---------------------------------------------------------------- gas */

#define PSI_N 4096
static double psi_tab[PSI_N + 1];
static double psi_key[3] = {0, 0, 0};

/* Flow function of the pressure ratio r = p_down / p_up. Below a pressure
 * difference LOW_DP (fraction of p_up) the law is scaled by sqrt(d / (d +
 * LOW_DP)), d = 1 - r: a finite slope, as a real restriction's low-Reynolds
 * flow has. Tabulated as psi / d on a uniform grid of u = sqrt(d), which is
 * smooth everywhere including d = 0 (so the flow is smooth through zero). */
static double psi_exact(double d, double g, double crit, double low) {
    double r = 1.0 - d;
    if (r < crit) r = crit;
    double q = pow(r, 1.0 / g);
    double a = 2.0 * g / (g - 1.0) * (q * q - q * r);
    return (a > 0 ? sqrt(a) : 0.0) * sqrt(d / (d + low));
}

static void psi_setup(const double *w) {
    if (psi_key[0] == w[W_GAMMA] && psi_key[1] == w[W_CRIT_RATIO] && psi_key[2] == w[W_LOW_DP])
        return;
    double g = w[W_GAMMA], crit = w[W_CRIT_RATIO], low = w[W_LOW_DP];
    for (int i = 1; i <= PSI_N; i++) {
        double u = (double)i / PSI_N, d = u * u;
        psi_tab[i] = psi_exact(d, g, crit, low) / d;
    }
    psi_tab[0] = sqrt(2.0 / low); /* d -> 0: psi ~ sqrt(2 d) sqrt(d / low) */
    psi_key[0] = w[W_GAMMA];
    psi_key[1] = w[W_CRIT_RATIO];
    psi_key[2] = w[W_LOW_DP];
}

static double psi(double r) {
    if (r >= 1.0) return 0.0;
    double d = r > 0 ? 1.0 - r : 1.0;
    double s = sqrt(d) * PSI_N;
    int i = (int)s;
    if (i >= PSI_N) return psi_tab[PSI_N] * d;
    double f = s - i;
    return d * (psi_tab[i] + f * (psi_tab[i + 1] - psi_tab[i]));
}

/* Signed mass flow a -> b through a nozzle of effective area A; *t_up gets the
 * temperature of the gas that flows. slope: the discharge coefficient's rise
 * with the pressure difference, Cd = Cd0 (1 + slope (1 - r)). */
static double nozzle(const double *w, double area, double slope, double pa, double ta, double pb,
                     double tb) {
    if (area <= 0) return 0.0;
    if (pa >= pb) {
        double r = pb / pa;
        return area * (1.0 + slope * (1.0 - r)) * pa * psi(r) / sqrt(w[W_R_GAS] * ta);
    }
    double r = pa / pb;
    return -area * (1.0 + slope * (1.0 - r)) * pb * psi(r) / sqrt(w[W_R_GAS] * tb);
}

/* Dynamic viscosity of air, Sutherland's law [Pa s]. */
static double viscosity(double t) {
    return 1.716e-5 * pow(t / 273.15, 1.5) * (273.15 + 110.4) / (t + 110.4);
}

/* The gate's seat leak: a slot of width ws and gap g across a land of length L.
 * Laminar (Poiseuille between plates, compressible): m = ws g^3 (p1^2 - p2^2) /
 * (24 mu L R T); inertial: Cd ws g through the nozzle law; the two act as
 * resistances in series, 1/m^2 = 1/m_lam^2 + 1/m_in^2. */
static double slot(const double *w, double ws, double gap, double p1, double t1, double p2) {
    if (ws <= 0 || gap <= 0 || p1 <= p2) return 0.0;
    double lam = ws * gap * gap * gap * (p1 * p1 - p2 * p2)
                 / (24.0 * viscosity(t1) * w[W_SLOT_LAND] * w[W_R_GAS] * t1);
    double in = nozzle(w, w[W_SLOT_CD] * ws * gap, 0.0, p1, t1, p2, t1);
    if (lam <= 0 || in <= 0) return 0.0;
    return 1.0 / sqrt(1.0 / (lam * lam) + 1.0 / (in * in));
}

/* Flow through the device (orifice meter or gate) from p1 (gas at t1) to p2,
 * p1 >= p2. With lift, the pressure difference under the gate's covered part
 * pushes it off its seat against a preload and its own stiffness; *lift_area
 * gets the extra curtain area. */
static double device(const double *w, const double *rp, double p1, double t1, double p2,
                     int lift, double *lift_area) {
    double m = nozzle(w, rp[R_DEVICE_AREA], rp[R_DEVICE_SHARP] > 0 ? w[W_CD_SLOPE] : 0.0, p1, t1,
                      p2, t1);
    m += slot(w, rp[R_SLOT_WIDTH], rp[R_SLOT_GAP], p1, t1, p2);
    double extra = 0.0;
    if (lift && rp[R_LIFT_AREA] > 0 && w[W_LIFT_K] > 0) {
        double l = ((p1 - p2) * rp[R_LIFT_AREA] - w[W_LIFT_F0]) / w[W_LIFT_K];
        if (l > w[W_LIFT_MAX]) l = w[W_LIFT_MAX];
        if (l > 0) {
            extra = w[W_LIFT_CD] * rp[R_SLOT_WIDTH] * l;
            m += nozzle(w, extra, 0.0, p1, t1, p2, t1);
        }
    }
    if (lift_area) *lift_area = extra;
    return m;
}

/* Valve port (area a_port) and device in series, no volume between: solve the
 * intermediate pressure so both carry the same flow. Returns the signed mass
 * flow u -> d; *pc the intermediate pressure, *lift_area the gate's lift area.
 * Forward (pu > pd) the gas passes the port, then the device; in reverse it
 * enters through the device and leaves through the port, and the gate is
 * pressed onto its seat (no lift). */
typedef struct {
    const double *w, *rp;
    int fwd;
    double a_port, pu, pd, t_up;
} Chain;

/* Flow into the intermediate volume minus flow out of it at pressure p: positive
 * at the low end of the bracket, negative at the high end, decreasing. */
static double chain_imbalance(const Chain *k, double p) {
    if (k->fwd)
        return nozzle(k->w, k->a_port, 0.0, k->pu, k->t_up, p, k->t_up)
               - device(k->w, k->rp, p, k->t_up, k->pd, 1, NULL);
    return device(k->w, k->rp, k->pd, k->t_up, p, 0, NULL)
           - nozzle(k->w, k->a_port, 0.0, p, k->t_up, k->pu, k->t_up);
}

static double series(const double *w, const double *rp, double a_port, double pu, double tu,
                     double pd, double td, double *pc, double *lift_area) {
    *lift_area = 0.0;
    *pc = pd;
    if (a_port <= 0 || pu == pd) return 0.0;
    Chain k = {w, rp, pu > pd, a_port, pu, pd, pu > pd ? tu : td};
    double a = k.fwd ? pd : pu, b = k.fwd ? pu : pd;
    double fa = chain_imbalance(&k, a), fb = chain_imbalance(&k, b);
    if (!(fa > 0 && fb < 0)) return 0.0; /* the device has no area: nothing flows */
    double tol = 1e-11 * (k.fwd ? pu : pd);
    for (int it = 0; it < 80 && fabs(b - a) > tol; it++) {
        double c = (a * fb - b * fa) / (fb - fa); /* Illinois (regula falsi) step */
        double fc = chain_imbalance(&k, c);
        if (fc == 0) {
            a = b = c;
            break;
        }
        if ((fc > 0) == (fb > 0)) {
            fa *= 0.5;
        } else {
            a = b;
            fa = fb;
        }
        b = c;
        fb = fc;
    }
    *pc = b;
    if (!k.fwd) return -nozzle(w, a_port, 0.0, b, k.t_up, pu, k.t_up);
    device(w, rp, b, k.t_up, pd, 1, lift_area);
    return nozzle(w, a_port, 0.0, pu, k.t_up, b, k.t_up);
}

/* Wall heat transfer coefficient of a duct-like node with through-flow mdot. */
static double heat_coefficient(const double *w, double mdot, double diameter, double t) {
    /* Re^0.8 smoothed below Re ~ 100, where forced convection is negligible anyway */
    double re = 4.0 * mdot / (M_PI * diameter * viscosity(t));
    double forced = 0.023 * (0.0259 / diameter) * (pow(re * re + 1e4, 0.4) - pow(1e4, 0.4)) * 0.8719;
    return w[W_HEAT_SCALE] * (w[W_H_STILL] + forced);
}

/* --------------------------------------------------------------- latex */

typedef struct {
    double force;     /* primary hyperelastic force A_w P(lambda) [N] */
    double stiffness; /* its derivative in x [N/m] */
    double energy;    /* strain energy per reference volume [J/m3] */
} Ogden;

static Ogden ogden(const double *w, double x) {
    Ogden o = {0, 0, 0};
    if (x <= 0) return o;
    double lam = 1.0 + x / w[W_REST_LENGTH], ll = log(lam);
    double mus[2] = {w[W_MU1], w[W_MU2]}, als[2] = {w[W_ALPHA1], w[W_ALPHA2]};
    double p = 0, dp = 0, e = 0;
    for (int k = 0; k < 2; k++) {
        double a = als[k], up = exp(a * ll), dn = 1.0 / up;
        p += mus[k] * (up - dn) / lam;
        dp += mus[k] * ((a - 1.0) * up + (a + 1.0) * dn) / (lam * lam);
        e += mus[k] / a * (up + dn - 2.0);
    }
    o.force = w[W_WALL_AREA] * p;
    o.stiffness = w[W_WALL_AREA] * dp / w[W_REST_LENGTH];
    o.energy = e;
    return o;
}

/* Ogden-Roxburgh softening factor below the largest energy seen. */
static double mullins(const double *w, double energy, double w_max) {
    if (w_max <= 0 || energy >= w_max || w[W_MULLINS_R] <= 0) return 1.0;
    return 1.0 - erf((w_max - energy) / (w[W_MULLINS_M] * w_max)) / w[W_MULLINS_R];
}

/* The tube's pull on the end cap without the Prony branches [N]: the softened
 * primary curve with internal friction, the buckled plateau and the housing
 * contact past rest length. */
static double tube_pull(const double *w, const double *rp, double x, double v, double z,
                        double w_max, Ogden *og) {
    Ogden o = ogden(w, x);
    if (og) *og = o;
    double keep = 1.0 - rp[R_DAMAGE];
    double f = keep * mullins(w, o.energy, w_max) * o.force * (1.0 + w[W_HYST_FRACTION] * z)
               + w[W_HYST_FORCE] * z;
    if (x < 0) {
        double fold = 1.0 - exp(x / w[W_BUCKLE_LENGTH]);
        f -= w[W_BUCKLE_FORCE] * fold - w[W_BUCKLE_DAMPING] * fold * v;
        double pen = rp[R_FOLD_X] - x;
        if (pen > 0) {
            double push = w[W_CONTACT_K] * pen * sqrt(pen) * (1.0 - w[W_CONTACT_C] * v);
            if (push > 0) f -= push;
        }
    }
    return f;
}

static double friction(double v, double viscous, double coulomb, double stat, double vs,
                       double eps) {
    double s = coulomb + (stat - coulomb) * exp(-(v / vs) * (v / vs));
    return viscous * v + s * tanh(v / eps);
}

/* --------------------------------------------------------------- rhs */

typedef struct {
    const double *w, *rp;
    int launch, clamped, attached, nodes, muffler;
    double t_open, t_ramp, p0g;
    /* last evaluation's auxiliaries */
    double accel, contact, pc, lift, p_node[N_GAS];
} Run;

/* The 3/2 valve's exhaust opening: nothing until the coil's current has built
 * up enough force to unseat the spool (VALVE_DEAD, plus VALVE_LATE for a coil
 * or spool that is slow to start), then the spool's travel, a smooth ramp over
 * VALVE_OPEN (or VALVE_RAMP for a sticky spool that creeps open). */
static double open_fraction(const Run *c, double t) {
    double s = t - c->t_open;
    if (s <= 0) return 0.0;
    double u = s / c->t_ramp;
    return u >= 1 ? 1.0 : u * u * (3.0 - 2.0 * u);
}

/* Whether the valve's opening changes within [t, t + h]. */
static int opening(const Run *c, double t, double h) {
    return t + h > c->t_open && t < c->t_open + c->t_ramp;
}

static double lever(const double *w, double x, double *dr) {
    double k = w[W_LEVER_RATIO] * w[W_LEVER_KAPPA] / w[W_LEVER_SPAN];
    if (dr) *dr = k;
    return w[W_LEVER_RATIO] + k * (x - w[W_LEVER_X_MID]);
}

/* Plate height above its primed position, up: y = -int_{x0}^{x} r(s) ds. */
static double plate_y(const double *w, double x0, double x) {
    double r0 = w[W_LEVER_RATIO], k = r0 * w[W_LEVER_KAPPA] / w[W_LEVER_SPAN];
    double xm = w[W_LEVER_X_MID];
    return -(r0 * (x - x0) + 0.5 * k * ((x - xm) * (x - xm) - (x0 - xm) * (x0 - xm)));
}

static void rhs(Run *c, double t, const double *y, double *dy) {
    const double *w = c->w, *rp = c->rp;
    double pa = w[W_P_ATM], ta = w[W_T_WALL], g = w[W_GAMMA];
    double cv = w[W_R_GAS] / (g - 1.0), cp = g * cv;
    double x = y[S_X], v = c->clamped ? 0.0 : y[S_V];
    double vol[N_GAS], p[N_GAS], temp[N_GAS], mdot[N_GAS], edot[N_GAS], through[N_GAS];
    vol[0] = w[W_BORE_AREA] * (w[W_REST_LENGTH] + x) + w[W_CAP_VOLUME];
    vol[1] = c->nodes == 2 ? w[W_HOSE_VOLUME] + w[W_VALVE_VOLUME] : w[W_HOSE_VOLUME];
    vol[2] = w[W_VALVE_VOLUME];
    vol[3] = w[W_MUFFLER_VOLUME];
    int used[N_GAS] = {1, 1, c->nodes == 3, c->muffler};
    for (int i = 0; i < N_GAS; i++) {
        mdot[i] = edot[i] = through[i] = 0.0;
        double m = y[S_M0 + 2 * i], u = y[S_U0 + 2 * i];
        if (used[i] && m > 0 && u > 0) {
            p[i] = (g - 1.0) * u / vol[i];
            temp[i] = u / (m * cv);
        } else {
            p[i] = pa;
            temp[i] = ta;
        }
        c->p_node[i] = p[i];
    }
    /* flow i -> j (signed), carrying the upstream gas's enthalpy */
#define FLOW(i, j, f)                                                                         \
    do {                                                                                      \
        double _f = (f), _t = _f >= 0 ? temp[i] : temp[j];                                    \
        mdot[i] -= _f; mdot[j] += _f;                                                         \
        edot[i] -= cp * _t * _f; edot[j] += cp * _t * _f;                                     \
        through[i] += 0.5 * fabs(_f); through[j] += 0.5 * fabs(_f);                          \
    } while (0)
    FLOW(0, 1, nozzle(w, w[W_JOIN1_AREA], 0.0, p[0], temp[0], p[1], temp[1]));
    int last = 1;
    if (c->nodes == 3) {
        FLOW(1, 2, nozzle(w, w[W_JOIN2_AREA], 0.0, p[1], temp[1], p[2], temp[2]));
        last = 2;
    }
#undef FLOW
    double vented = 0.0;
    /* end-cap seal to atmosphere */
    double seal = nozzle(w, w[W_SEAL_AREA], 0.0, p[0], temp[0], pa, ta);
    mdot[0] -= seal;
    edot[0] -= cp * (seal >= 0 ? temp[0] : ta) * seal;
    vented += seal;
    /* exhaust: valve port + device, into the muffler or the atmosphere */
    double a_open = open_fraction(c, t);
    double pd = c->muffler ? p[3] : pa, td = c->muffler ? temp[3] : ta;
    double pc, lift;
    double ex = series(w, rp, a_open * w[W_PORT_AREA], p[last], temp[last], pd, td, &pc, &lift);
    double tex = ex >= 0 ? temp[last] : td;
    mdot[last] -= ex;
    edot[last] -= cp * tex * ex;
    through[last] += 0.5 * fabs(ex);
    if (c->muffler) {
        mdot[3] += ex;
        edot[3] += cp * tex * ex;
        through[3] += 0.5 * fabs(ex);
        double out = nozzle(w, w[W_MUFFLER_AREA], 0.0, p[3], temp[3], pa, ta);
        mdot[3] -= out;
        edot[3] -= cp * (out >= 0 ? temp[3] : ta) * out;
        through[3] += 0.5 * fabs(out);
        vented += out;
    } else {
        vented += ex;
    }
    c->pc = pc;
    c->lift = lift;
    /* wall heat exchange; work of the moving end cap on the tube's gas */
    double diam[N_GAS] = {w[W_BORE_DIAMETER], w[W_HOSE_DIAMETER], w[W_VALVE_DIAMETER],
                          w[W_VALVE_DIAMETER]};
    double len = w[W_REST_LENGTH] + x;
    if (len < 0.1 * w[W_REST_LENGTH]) len = 0.1 * w[W_REST_LENGTH];
    double wall[N_GAS] = {M_PI * w[W_BORE_DIAMETER] * len + 2.0 * w[W_BORE_AREA],
                          c->nodes == 2 ? w[W_HOSE_WALL_AREA] + w[W_VALVE_WALL_AREA]
                                        : w[W_HOSE_WALL_AREA],
                          w[W_VALVE_WALL_AREA], w[W_MUFFLER_WALL_AREA]};
    for (int i = 0; i < N_GAS; i++) {
        if (!used[i]) {
            dy[S_M0 + 2 * i] = dy[S_U0 + 2 * i] = 0.0;
            continue;
        }
        double h = heat_coefficient(w, through[i], diam[i], temp[i]);
        edot[i] += h * wall[i] * (ta - temp[i]);
        dy[S_M0 + 2 * i] = mdot[i];
        dy[S_U0 + 2 * i] = edot[i];
    }
    dy[S_U0] -= p[0] * w[W_BORE_AREA] * v;

    /* latex */
    Ogden o;
    double z = y[S_Z];
    double pull = tube_pull(w, rp, x, v, z, rp[R_W_MAX], &o) + y[S_Q1] + y[S_Q2];
    double k_e = (1.0 - rp[R_DAMAGE]) * o.stiffness;
    dy[S_Q1] = -y[S_Q1] / w[W_PRONY_TAU1] + w[W_PRONY_G1] * k_e * v;
    dy[S_Q2] = -y[S_Q2] / w[W_PRONY_TAU2] + w[W_PRONY_G2] * k_e * v;
    dy[S_Z] = (v - sqrt(v * v + 1e-8) * z) / w[W_HYST_LENGTH]; /* |v|, smoothed below 0.1 mm/s */

    /* end-cap motion */
    double eps = w[W_FRICTION_EPS_V];
    double fp = (p[0] - pa) * w[W_BORE_AREA];
    double guide = friction(v, w[W_GUIDE_VISCOUS], w[W_GUIDE_COULOMB] * rp[R_COULOMB_SCALE],
                            w[W_GUIDE_STATIC] * rp[R_COULOMB_SCALE], w[W_STRIBECK_V], eps);
    double a, contact = 0.0;
    if (!c->launch) {
        a = (fp - pull - guide) / w[W_CAP_MASS];
    } else {
        double gr = w[W_GRAVITY], dr, r = lever(w, x, &dr);
        double mp = w[W_PLATE_MASS] + (c->attached ? w[W_PAYLOAD_MASS] : 0.0);
        double mass = w[W_CAP_MASS] + mp * r * r, ydot = -r * v;
        double plate = w[W_PLATE_VISCOUS] * ydot + w[W_PLATE_COULOMB] * tanh(ydot / eps);
        double rest = fp - pull - guide + (w[W_CAP_MASS] + mp * r) * gr + r * plate
                      - mp * r * dr * v * v;
        if (c->attached) {
            /* an off-centre payload tilts the plate: guide friction in
             * proportion to the payload's contact force N = m (g + y'') */
            double bs = rp[R_TILT] * tanh(ydot / eps), mpay = w[W_PAYLOAD_MASS];
            a = (rest + r * bs * mpay * (gr - dr * v * v)) / (mass + r * r * bs * mpay);
            contact = mpay * (gr - r * a - dr * v * v);
        } else {
            a = rest / mass;
        }
    }
    if (c->clamped) a = 0.0;
    dy[S_X] = v;
    dy[S_V] = a;
    c->accel = a;
    c->contact = contact;

    /* integrals: vented mass; gate pressure and lift area over the stroke */
    double pl = p[last] - pa, on = 0.5 * (1.0 + tanh((pl - 0.05 * c->p0g) / (0.02 * c->p0g + 1.0)));
    double weight = a_open * on;
    dy[S_VENT] = vented;
    dy[S_PINT] = weight * (pc - pd);
    dy[S_AINT] = weight * lift;
    dy[S_TINT] = weight;
}

/* -------------------------------------------------------- linear algebra */

static int lu(double *m, int *piv, int n) {
    for (int k = 0; k < n; k++) {
        int best = k;
        double big = fabs(m[k * n + k]);
        for (int i = k + 1; i < n; i++)
            if (fabs(m[i * n + k]) > big) big = fabs(m[i * n + k]), best = i;
        if (big == 0) return -1;
        piv[k] = best;
        if (best != k)
            for (int j = 0; j < n; j++) {
                double tmp = m[k * n + j];
                m[k * n + j] = m[best * n + j];
                m[best * n + j] = tmp;
            }
        for (int i = k + 1; i < n; i++) {
            double f = m[i * n + k] /= m[k * n + k];
            if (f != 0)
                for (int j = k + 1; j < n; j++) m[i * n + j] -= f * m[k * n + j];
        }
    }
    return 0;
}

/* Solve with the factors of lu(): the row interchanges first (lu() swapped whole
 * rows, multipliers included), then the unit-lower and upper triangles. */
static void lu_solve(const double *m, const int *piv, int n, double *b) {
    for (int k = 0; k < n; k++)
        if (piv[k] != k) {
            double tmp = b[k];
            b[k] = b[piv[k]];
            b[piv[k]] = tmp;
        }
    for (int k = 0; k < n; k++)
        for (int i = k + 1; i < n; i++) b[i] -= m[i * n + k] * b[k];
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int j = i + 1; j < n; j++) s -= m[i * n + j] * b[j];
        b[i] = s / m[i * n + i];
    }
}

/* --------------------------------------------------------- integration */

static void initial_state(Run *c, double *y) {
    const double *w = c->w, *rp = c->rp;
    memset(y, 0, NS * sizeof(double));
    double cv = w[W_R_GAS] / (w[W_GAMMA] - 1.0);
    y[S_X] = rp[R_X0];
    y[S_Q1] = rp[R_Q1];
    y[S_Q2] = rp[R_Q2];
    y[S_Z] = rp[R_Z0];
    double vol[N_GAS] = {w[W_BORE_AREA] * (w[W_REST_LENGTH] + rp[R_X0]) + w[W_CAP_VOLUME],
                         c->nodes == 2 ? w[W_HOSE_VOLUME] + w[W_VALVE_VOLUME] : w[W_HOSE_VOLUME],
                         w[W_VALVE_VOLUME], w[W_MUFFLER_VOLUME]};
    int used[N_GAS] = {1, 1, c->nodes == 3, c->muffler};
    for (int i = 0; i < N_GAS; i++) {
        if (!used[i]) continue;
        /* primed: every node upstream of the valve at the supply, the muffler at
         * atmosphere; gas at T0 (the wall temperature unless the prime was short) */
        double p = i == 3 ? w[W_P_ATM] : rp[R_P0], t = i == 3 ? w[W_T_WALL] : rp[R_T0];
        y[S_M0 + 2 * i] = p * vol[i] / (w[W_R_GAS] * t);
        y[S_U0 + 2 * i] = y[S_M0 + 2 * i] * cv * t;
    }
}

static double gas_mass(const double *y) {
    return y[S_M0] + y[S_M1] + y[S_M2] + y[S_MM];
}

/* Shampine-Reichelt Rosenbrock (2,3): one attempted step of size h from (t, y)
 * with f0 = f(t, y); J the Jacobian (reused between steps); returns the scaled
 * error norm and fills yn, fn = f(t + h, yn). */
static double ros_step(Run *c, double t, const double *y, const double *f0, const double *jac,
                       double h, const double *scale, double *yn, double *fn, int *fail) {
    const double d = 1.0 / (2.0 + M_SQRT2), e32 = 6.0 + M_SQRT2;
    double wm[NS * NS], k1[NS], k2[NS], k3[NS], f1[NS], tmp[NS], dt_f[NS];
    int piv[NS];
    for (int i = 0; i < NS; i++)
        for (int j = 0; j < NS; j++) wm[i * NS + j] = (i == j) - h * d * jac[i * NS + j];
    if (lu(wm, piv, NS)) {
        *fail = 1;
        return 1e9;
    }
    /* explicit time dependence (the valve's opening), by a forward difference */
    if (opening(c, t, h)) {
        double dt = 1e-8;
        rhs(c, t + dt, y, tmp);
        for (int i = 0; i < NS; i++) dt_f[i] = (tmp[i] - f0[i]) / dt;
    } else {
        for (int i = 0; i < NS; i++) dt_f[i] = 0.0;
    }
    for (int i = 0; i < NS; i++) k1[i] = f0[i] + h * d * dt_f[i];
    lu_solve(wm, piv, NS, k1);
    for (int i = 0; i < NS; i++) tmp[i] = y[i] + 0.5 * h * k1[i];
    rhs(c, t + 0.5 * h, tmp, f1);
    for (int i = 0; i < NS; i++) k2[i] = f1[i] - k1[i];
    lu_solve(wm, piv, NS, k2);
    for (int i = 0; i < NS; i++) {
        k2[i] += k1[i];
        yn[i] = y[i] + h * k2[i];
    }
    rhs(c, t + h, yn, fn);
    for (int i = 0; i < NS; i++)
        k3[i] = fn[i] - e32 * (k2[i] - f1[i]) - 2.0 * (k1[i] - f0[i]) + h * d * dt_f[i];
    lu_solve(wm, piv, NS, k3);
    double err = 0.0;
    for (int i = 0; i < NS; i++) {
        double e = h / 6.0 * (k1[i] - 2.0 * k2[i] + k3[i]);
        double s = scale[i] * c->w[W_RTOL] + c->w[W_RTOL] * fmax(fabs(y[i]), fabs(yn[i]));
        double q = fabs(e) / s;
        if (!(q <= err)) err = q; /* NaN propagates as a failure */
    }
    *fail = 0;
    return err;
}

static void jacobian(Run *c, double t, const double *y, const double *f0, const double *scale,
                     double *jac) {
    double yp[NS], fp[NS];
    memcpy(yp, y, sizeof yp);
    for (int j = 0; j < NS; j++) {
        double dlt = 1e-7 * fmax(fabs(y[j]), scale[j]);
        if (scale[j] >= 1e29) { /* an integral: nothing depends on it */
            for (int i = 0; i < NS; i++) jac[i * NS + j] = 0.0;
            continue;
        }
        yp[j] = y[j] + dlt;
        rhs(c, t, yp, fp);
        for (int i = 0; i < NS; i++) jac[i * NS + j] = (fp[i] - f0[i]) / dlt;
        yp[j] = y[j];
    }
}

#define JAC_REUSE 6

static void store(double *buf, int k, double t, const double *y, double p0g) {
    buf[k * SAMPLE + 0] = t;
    buf[k * SAMPLE + 1] = y[S_X];
    buf[k * SAMPLE + 2] = y[S_V];
    buf[k * SAMPLE + 3] = p0g;
}

/* Integrate n runs (rows of `runs`, R_COUNT wide). samples: n x max_samples x
 * SAMPLE doubles (t, x, v, tube gauge p) at every accepted step; out: n x
 * O_COUNT. Returns the number of runs that failed. */
int simulate(const double *w, const double *runs, int n, int max_samples, double *samples,
             double *out) {
    psi_setup(w);
    int failed = 0;
    for (int k = 0; k < n; k++) {
        const double *rp = runs + (size_t)k * R_COUNT;
        double *o = out + (size_t)k * O_COUNT, *buf = samples + (size_t)k * max_samples * SAMPLE;
        memset(o, 0, O_COUNT * sizeof(double));
        Run c;
        memset(&c, 0, sizeof c);
        c.w = w;
        c.rp = rp;
        c.launch = rp[R_LAUNCH] > 0;
        c.clamped = rp[R_CLAMPED] > 0;
        c.attached = c.launch;
        c.nodes = (int)w[W_N_NODES];
        c.muffler = w[W_MUFFLER_VOLUME] > 0;
        c.t_open = w[W_VALVE_DEAD] + rp[R_VALVE_LATE];
        c.t_ramp = rp[R_VALVE_RAMP] > 0 ? rp[R_VALVE_RAMP] : w[W_VALVE_OPEN];
        c.p0g = rp[R_P0] - w[W_P_ATM];
        double y[NS], yn[NS], f0[NS], fn[NS], jac[NS * NS], scale[NS];
        initial_state(&c, y);
        double m_total = gas_mass(y), u_total = y[S_U0] + y[S_U1] + y[S_U2] + y[S_UM];
        double typ[NS] = {0.05, 1.0, 1.0, 1.0, 1.0, m_total, u_total, m_total, u_total,
                          m_total, u_total, m_total, u_total, 1e30, 1e30, 1e30, 1e30};
        memcpy(scale, typ, sizeof scale);
        o[O_MASS_START] = m_total;
        double t = 0.0, h = 2e-6, t_end = rp[R_T_END], x0 = rp[R_X0];
        rhs(&c, t, y, f0);
        int ns = 0, steps = 0, rejected = 0, jac_age = JAC_REUSE, status = 0;
        store(buf, ns++, t, y, c.p_node[0] - w[W_P_ATM]);
        double quiet_since = -1.0, y_old = 0.0, ydot_old = 0.0, n_prev = c.contact, h_next = 0.0;
        int stopped = 0;
        while (t < t_end && !stopped) {
            if (h > w[W_H_MAX]) h = w[W_H_MAX];
            if (t + h > t_end) h = t_end - t;
            if (jac_age >= JAC_REUSE) {
                jacobian(&c, t, y, f0, scale, jac);
                jac_age = 0;
            }
            int fail;
            double err = ros_step(&c, t, y, f0, jac, h, scale, yn, fn, &fail);
            if (fail || !(err <= 1.0)) {
                rejected++;
                h *= (fail || !(err < 1e9)) ? 0.25 : fmax(0.2, 0.8 * pow(err, -1.0 / 3.0));
                jac_age = JAC_REUSE;
                if (h < 1e-11) {
                    status = 3;
                    break;
                }
                continue;
            }
            if (c.launch && c.attached && c.contact < 0 && yn[S_V] < 0) {
                /* the payload leaves a rising plate when its contact force reaches zero: land
                 * the step on that instant (secant on the step size), then
                 * carry on with the plate alone */
                if (h > 2e-7) {
                    double frac = n_prev > 0 ? n_prev / (n_prev - c.contact) : 0.5;
                    h *= fmin(fmax(frac, 0.05), 0.95);
                    rejected++;
                    continue;
                }
                c.attached = 0;
                o[O_SEPARATED] = 1.0;
                o[O_T_SEP] = t + h;
                o[O_Y_SEP] = plate_y(w, x0, yn[S_X]);
                o[O_YDOT_SEP] = -lever(w, yn[S_X], NULL) * yn[S_V];
                y_old = o[O_Y_SEP];
                ydot_old = o[O_YDOT_SEP];
                rhs(&c, t + h, yn, fn);
                jac_age = JAC_REUSE;
                h_next = 1e-6;
            }
            t += h;
            memcpy(y, yn, sizeof y);
            memcpy(f0, fn, sizeof f0);
            steps++;
            jac_age++;
            double gauge_max = 0.0;
            for (int i = 0; i < N_GAS; i++)
                if (c.p_node[i] - w[W_P_ATM] > gauge_max) gauge_max = c.p_node[i] - w[W_P_ATM];
            if (ns < max_samples) {
                store(buf, ns++, t, y, c.p_node[0] - w[W_P_ATM]);
            } else {
                status = 2;
                break;
            }
            if (c.launch && o[O_SEPARATED] > 0) {
                double r = lever(w, y[S_X], NULL), yy = plate_y(w, x0, y[S_X]);
                double ydot = -r * y[S_V];
                if (ydot <= 0 && ydot_old > 0) {
                    /* plate's stroke ends: top of its path, y' linear in the step */
                    double frac = ydot_old / (ydot_old - ydot);
                    o[O_Y_FINAL] = y_old + 0.5 * ydot_old * frac * h;
                    stopped = 1;
                }
                y_old = yy;
                ydot_old = ydot;
            }
            if (!c.launch) {
                int quiet = fabs(y[S_V]) < 1e-3 && gauge_max < 200.0 && t > 0.05;
                if (!quiet) quiet_since = -1.0;
                else if (quiet_since < 0) quiet_since = t;
                else if (t - quiet_since > 0.04) stopped = 1;
            }
            if (c.attached) n_prev = c.contact;
            if (h_next > 0) {
                h = h_next;
                h_next = 0.0;
            } else {
                double fac = err > 0 ? 0.8 * pow(err, -1.0 / 3.0) : 5.0;
                h *= fmin(fmax(fac, 0.2), 5.0);
            }
        }
        o[O_STATUS] = status;
        o[O_N_SAMPLES] = ns;
        o[O_MASS_END] = gas_mass(y);
        o[O_VENTED] = y[S_VENT];
        o[O_GATE_P_INT] = y[S_PINT];
        o[O_LIFT_A_INT] = y[S_AINT];
        o[O_VENT_T_INT] = y[S_TINT];
        o[O_T_LAST] = t;
        o[O_N_STEPS] = steps;
        o[O_N_REJECTED] = rejected;
        if (c.launch && o[O_SEPARATED] > 0) {
            if (!stopped) o[O_Y_FINAL] = y_old; /* still rising at the end of the record */
            double apex = o[O_Y_SEP] + o[O_YDOT_SEP] * o[O_YDOT_SEP] / (2.0 * w[W_GRAVITY]);
            double hgt = apex - o[O_Y_FINAL];
            o[O_HEIGHT] = hgt > 0 ? hgt : 0.0;
        }
        if (status) failed++;
    }
    return failed;
}

/* --------------------------------------------------- quasi-static tests */

/* Net outward force on the cap at x (gauge pressure force minus the tube's
 * pull with the Prony branches after the substep), for the static solvers. */
typedef struct {
    const double *w, *rp;
    double x_old, z_old, q1, q2, decay1, decay2, phi1, phi2, fe_old, w_max;
} Quasi;

static double quasi_pull(const Quasi *s, double x, double *z_new, double *q1n, double *q2n) {
    double sgn = x > s->x_old ? 1.0 : (x < s->x_old ? -1.0 : 0.0);
    double z = sgn == 0 ? s->z_old
                        : sgn + (s->z_old - sgn) * exp(-fabs(x - s->x_old) / s->w[W_HYST_LENGTH]);
    Ogden o;
    double pull = tube_pull(s->w, s->rp, x, 0.0, z, s->w_max, &o);
    double fe = (1.0 - s->rp[R_DAMAGE]) * o.force, dfe = fe - s->fe_old;
    double q1 = s->q1 * s->decay1 + s->w[W_PRONY_G1] * dfe * s->phi1;
    double q2 = s->q2 * s->decay2 + s->w[W_PRONY_G2] * dfe * s->phi2;
    if (z_new) *z_new = z;
    if (q1n) *q1n = q1;
    if (q2n) *q2n = q2;
    return pull + q1 + q2;
}

static double relax(double dt, double tau, double *phi) {
    double u = dt / tau;
    *phi = u > 1e-9 ? (1.0 - exp(-u)) / u : 1.0;
    return exp(-u);
}

/* One quasi-static substep of length dt at outward load `load` [N] (gauge
 * pressure force, plus weights): the cap sticks while the net force is within
 * the static friction, else it slides to where the net force equals the
 * sliding friction. Updates state = {x, q1, q2, z, w_max}. */
static void quasi_step(const double *w, const double *rp, double *state, double load, double dt,
                       double f_static, double f_slide) {
    Quasi s;
    s.w = w;
    s.rp = rp;
    s.x_old = state[0];
    s.q1 = state[1];
    s.q2 = state[2];
    s.z_old = state[3];
    s.w_max = state[4];
    s.decay1 = relax(dt, w[W_PRONY_TAU1], &s.phi1);
    s.decay2 = relax(dt, w[W_PRONY_TAU2], &s.phi2);
    Ogden o = ogden(w, s.x_old);
    s.fe_old = (1.0 - rp[R_DAMAGE]) * o.force;
    double q1, q2, z;
    double net = load - quasi_pull(&s, s.x_old, &z, &q1, &q2);
    if (fabs(net) > f_static) {
        double dir = net > 0 ? 1.0 : -1.0, target = dir * f_slide;
        double lo = s.x_old, hi = s.x_old;
        double span = 0.001;
        /* bracket where load - pull(x) = target, walking in the direction of motion */
        for (int i = 0; i < 60; i++) {
            hi = s.x_old + dir * span;
            if ((load - quasi_pull(&s, hi, NULL, NULL, NULL) - target) * dir <= 0) break;
            lo = hi;
            span *= 2.0;
        }
        for (int i = 0; i < 60; i++) {
            double mid = 0.5 * (lo + hi);
            if ((load - quasi_pull(&s, mid, NULL, NULL, NULL) - target) * dir > 0) lo = mid;
            else hi = mid;
        }
        double x = 0.5 * (lo + hi);
        quasi_pull(&s, x, &z, &q1, &q2);
        state[0] = x;
        Ogden on = ogden(w, x);
        if (on.energy > state[4]) state[4] = on.energy;
    }
    state[1] = q1;
    state[2] = q2;
    state[3] = z;
}

/* The static test: for each reading i the regulator ramps the held gauge
 * pressure from the last value to p[i] over ramp[i] s, holds it dwell[i] s, and
 * the displacement is read at the end. The cap lies on its guide rods (no
 * weight). state = {x, q1, q2, z, w_max} in/out; x_out[i] the readings. */
void static_sweep(const double *w, const double *p, const double *ramp, const double *dwell,
                  int n, double *state, double *x_out) {
    double rp[R_COUNT];
    memset(rp, 0, sizeof rp);
    rp[R_FOLD_X] = -1.0;
    double area = w[W_BORE_AREA], p_last = 0.0;
    double fs = w[W_GUIDE_STATIC], fc = w[W_GUIDE_COULOMB];
    for (int i = 0; i < n; i++) {
        const int n_ramp = 8, n_hold = 12;
        for (int k = 1; k <= n_ramp; k++) {
            double pk = p_last + (p[i] - p_last) * k / n_ramp;
            quasi_step(w, rp, state, pk * area, ramp[i] / n_ramp, fs, fc);
        }
        /* hold: geometric substeps, the viscoelastic creep is fastest first */
        double t_done = 0.0, dt0 = dwell[i] * (1.5 - 1.0) / (pow(1.5, n_hold) - 1.0);
        for (int k = 0; k < n_hold; k++) {
            double dt = dt0 * pow(1.5, k);
            quasi_step(w, rp, state, p[i] * area, dt, fs, fc);
            t_done += dt;
        }
        x_out[i] = state[0];
        p_last = p[i];
    }
}

/* Primed rest states of n runs. Per run (arrays of n): gauge pressure p0g, weight
 * the outward load on the cap besides the pressure [N] (launch rig: cap, plate
 * and payload weights through the linkage; computed here when launch[i] > 0),
 * hold the friction force that stopped the cap short of equilibrium [N], relax1/2
 * the fraction of each Prony branch's loading left at the exhaust command,
 * damage, w_max. Outputs x0, q1, q2 and the strain energy at x0. */
void primed(const double *w, int n, const double *p0g, const double *launch, const double *hold,
            const double *relax1, const double *relax2, const double *damage,
            const double *w_max, double *x0, double *q1, double *q2, double *energy) {
    double rp[R_COUNT];
    memset(rp, 0, sizeof rp);
    rp[R_FOLD_X] = -1.0;
    for (int k = 0; k < n; k++) {
        rp[R_DAMAGE] = damage[k];
        double lo = 0.0, hi = 3.0 * w[W_REST_LENGTH];
        for (int it = 0; it < 80; it++) {
            double x = 0.5 * (lo + hi);
            double load = p0g[k] * w[W_BORE_AREA] - hold[k];
            if (launch[k] > 0) {
                double r = lever(w, x, NULL);
                load += (w[W_CAP_MASS] + (w[W_PLATE_MASS] + w[W_PAYLOAD_MASS]) * r) * w[W_GRAVITY];
            }
            Ogden o = ogden(w, x);
            double fe = (1.0 - damage[k]) * o.force;
            double pull = tube_pull(w, rp, x, 0.0, 1.0, w_max[k], NULL)
                          + fe * (w[W_PRONY_G1] * relax1[k] + w[W_PRONY_G2] * relax2[k]);
            if (pull < load) lo = x;
            else hi = x;
        }
        double x = 0.5 * (lo + hi);
        Ogden o = ogden(w, x);
        double fe = (1.0 - damage[k]) * o.force;
        x0[k] = x;
        q1[k] = w[W_PRONY_G1] * relax1[k] * fe;
        q2[k] = w[W_PRONY_G2] * relax2[k] * fe;
        energy[k] = o.energy;
    }
}

/* The elastic pull of the tube at rest states (tests, truth): n extensions. */
void pull_at(const double *w, int n, const double *x, const double *z, double w_max,
             double *out) {
    double rp[R_COUNT];
    memset(rp, 0, sizeof rp);
    rp[R_FOLD_X] = -1.0;
    for (int k = 0; k < n; k++) out[k] = tube_pull(w, rp, x[k], 0.0, z[k], w_max, NULL);
}

/* Steady drop test: the supply (absolute, gas at T_wall) feeds the device (rows
 * of `runs` give its DEVICE_AREA, DEVICE_SHARP, SLOT_WIDTH, SLOT_GAP), which
 * discharges through the fixture's outlet (a nozzle of area `fixture`) to
 * atmosphere. drop = supply - p_between, where the two flows match. */
void steady_drop(const double *w, const double *runs, int n, const double *supply_abs,
                 double fixture, double *drop) {
    psi_setup(w);
    double t = w[W_T_WALL], pa = w[W_P_ATM];
    for (int k = 0; k < n; k++) {
        const double *rp = runs + (size_t)k * R_COUNT;
        double ps = supply_abs[k];
        if (ps <= pa) {
            drop[k] = 0.0;
            continue;
        }
        double lo = pa, hi = ps;
        for (int it = 0; it < 80; it++) {
            double mid = 0.5 * (lo + hi);
            double in = device(w, rp, ps, t, mid, 0, NULL);
            double out = nozzle(w, fixture, 0.0, mid, t, pa, t);
            if (in > out) lo = mid;
            else hi = mid;
        }
        drop[k] = ps - 0.5 * (lo + hi);
    }
}

/* Upstream pressure at which a nozzle of effective area ``area`` (Cd constant, as the
 * joints and the port are modelled in rhs) passes mass flow m into pd, gas at t. The
 * flow rises with the upstream pressure without bound (choked, in proportion), so a
 * bracket doubled until it holds m is then bisected. */
static double upstream_for(const double *w, double area, double m, double pd, double t) {
    double lo = pd, hi = 2.0 * pd;
    while (nozzle(w, area, 0.0, hi, t, pd, t) < m && hi < 1e10) hi *= 2.0;
    for (int it = 0; it < 100; it++) {
        double mid = 0.5 * (lo + hi);
        if (nozzle(w, area, 0.0, mid, t, pd, t) < m) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* The exhaust path's drop test, the gate taken off: the supply drives gas through
 * the tube's end fitting, (in 3-node worlds) the hose's joint into the valve body,
 * and the valve's open exhaust port, then out through the fixture; drop[k] is the
 * pressure lost across the path. Steady, so the volumes between do not matter and
 * every element carries the same flow, found by bisection on that flow. */
void path_drop(const double *w, int n, const double *supply_abs, double fixture,
               double *drop) {
    psi_setup(w);
    double t = w[W_T_WALL], pa = w[W_P_ATM];
    double areas[3];
    int n_el = 0;
    areas[n_el++] = w[W_JOIN1_AREA];
    if ((int)w[W_N_NODES] == 3) areas[n_el++] = w[W_JOIN2_AREA];
    areas[n_el++] = w[W_PORT_AREA];
    for (int k = 0; k < n; k++) {
        double ps = supply_abs[k];
        drop[k] = 0.0;
        if (ps <= pa || fixture <= 0) continue;
        double m_lo = 0.0, m_hi = nozzle(w, fixture, 0.0, ps, t, pa, t), out = pa;
        for (int it = 0; it < 100; it++) {
            double m = 0.5 * (m_lo + m_hi);
            double p_out = upstream_for(w, fixture, m, pa, t), p = p_out;
            for (int e = n_el - 1; e >= 0; e--) p = upstream_for(w, areas[e], m, p, t);
            if (p > ps) {
                m_hi = m;
            } else {
                m_lo = m;
                out = p_out;
            }
        }
        drop[k] = ps - out;
    }
}

/* Mass flow of the exhaust path (valve port fully open + device) from a node at
 * (pu, tu) to pd, and the intermediate pressure (tests). */
double exhaust_flow(const double *w, const double *rp, double pu, double tu, double pd,
                    double *pc) {
    psi_setup(w);
    double lift;
    return series(w, rp, w[W_PORT_AREA], pu, tu, pd, w[W_T_WALL], pc, &lift);
}
