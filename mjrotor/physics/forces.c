/*
 * mjrotor's force model for MuJoCo: the state-dependent forces of a multirotor, evaluated where
 * MuJoCo evaluates the dynamics -- at every stage of RK4 -- through MuJoCo's physics callbacks.
 *
 *   mjrotor_act_dyn   motor model on omega (actuators with dyntype="user"):
 *                     d omega/dt = (omega_c - omega) / tau, tau = tau_up when spinning up and
 *                     tau_down when spinning down, idle speed omega_min, omega_max, optional slew limit;
 *                     a command < 0 switches the motor off: it gives no torque and the rotor
 *                     free-wheels against its own drag, d omega/dt = -(d / J) omega^2
 *   mjrotor_act_gain  gain = omega (gaintype="user"), so the actuator force is omega^2 and
 *                     qfrc_actuator = Gamma_B column * omega^2 (gear = CAS column, eq. 16)
 *   mjrotor_passive   per vehicle, added to qfrc_passive: the rotors' gyroscopic torque (eq. 10),
 *                     the reaction torque of accelerating rotors, rotor aerodynamics from each hub's
 *                     air-relative velocity (rotor drag / H-force with induced inflow, translational
 *                     lift, blade flapping), ground effect, and linear + quadratic body drag
 *                     against the air.
 *
 * Parameters live in the model (custom numeric "mjrotor", written by mjrotor/physics/forcemodel.py,
 * whose constants mirror the layout below; a test checks that they agree); the wind at the three
 * RK4 stage times of the current step lives in each MjData's userdata, written by the engine.
 * Everything here is a pure function of (model, data): safe on mujoco.batch's threads.
 * The same model is written in Python in forcemodel.py (the fallback when no C compiler is
 * present); tests hold the two equal.
 */
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

#define MJR_MAGIC 20261215.0
#define MJR_LAYOUT_VERSION 1
#define BLOCK_HEADER 4   /* magic, n_vehicles, has_ground, ground_z */
#define VEH_HEADER 20
#define ROTOR_SIZE 14
#define MOTOR_PRM_MAGIC 5
#define MOTOR_PRM_DRAG_PER_J 6  /* d / J of the rotor: its free-wheeling deceleration per omega^2 */

/* vehicle header fields */
#define V_QPOSADR 0
#define V_DOFADR 1
#define V_NROTOR 2
#define V_ACT0 3
#define V_WIND 4      /* userdata address of the vehicle's 9 wind values, 0: no wind */
#define V_MODE 5
#define V_CLIN 6      /* 3: linear drag, N s/m, body frame */
#define V_CANG 9      /* 3: angular drag, N m s/rad */
#define V_CQUAD 12    /* 3: quadratic (parasitic) drag c_Dx, c_Dy, c_Dz, N s^2/m^2 */
#define V_FLAGS 15
#define V_SHEAR 16    /* wind shear exponent (power law), 0: uniform */
#define V_SHEAR_Z 17  /* reference height of the shear law, m */

/* rotor fields */
#define R_POS 0
#define R_AXIS 3
#define R_SPIN 6
#define R_J 7
#define R_B 8
#define R_KD 9
#define R_KZ 10
#define R_KH 11
#define R_KFLAP 12
#define R_RADIUS 13

enum { MODE_DIRECT = 0, MODE_OMEGA2_FILTER = 1, MODE_OMEGA = 2 };
enum { F_GYRO = 1, F_REACTION = 2, F_AERO = 4, F_GROUND = 8, F_DRAG = 16 };

/* the layout, for the Python side to check against its own constants */
void mjrotor_layout(double* out) {
  out[0] = MJR_MAGIC;
  out[1] = MJR_LAYOUT_VERSION;
  out[2] = BLOCK_HEADER;
  out[3] = VEH_HEADER;
  out[4] = ROTOR_SIZE;
  out[5] = MOTOR_PRM_MAGIC;
  out[6] = sizeof(mjtNum);
  out[7] = MOTOR_PRM_DRAG_PER_J;
}

static const mjtNum* find_block(const mjModel* m) {
  for (int i = 0; i < m->nnumeric; i++) {
    if (strcmp(m->names + m->name_numericadr[i], "mjrotor") == 0) {
      const mjtNum* p = m->numeric_data + m->numeric_adr[i];
      if (m->numeric_size[i] >= BLOCK_HEADER && p[0] == MJR_MAGIC) return p;
      return NULL;
    }
  }
  return NULL;
}

/* prm: actuator_dynprm row = tau_up, tau_down, slew (0: none), omega_min, omega_max, magic, d / J */
static mjtNum motor_rate(const mjtNum* prm, mjtNum w, mjtNum ctrl) {
  if (ctrl < 0) { /* the motor is off: the rotor free-wheels (no rotor inertia: it stops with tau_down) */
    if (prm[MOTOR_PRM_DRAG_PER_J] > 0) return -prm[MOTOR_PRM_DRAG_PER_J] * w * (w > 0 ? w : -w);
    return -w / prm[1];
  }
  mjtNum wc = ctrl > 0 ? sqrt(ctrl) : 0;  /* ctrl = omega_c^2; 0 stops the motor (braking with tau_down) */
  if (wc > 0 && wc < prm[3]) wc = prm[3];
  if (wc > prm[4]) wc = prm[4];
  mjtNum tau = wc >= w ? prm[0] : prm[1];
  mjtNum rate = (wc - w) / tau;
  if (prm[2] > 0) {
    if (rate > prm[2]) rate = prm[2];
    if (rate < -prm[2]) rate = -prm[2];
  }
  return rate;
}

mjtNum mjrotor_act_dyn(const mjModel* m, const mjData* d, int id) {
  const mjtNum* prm = m->actuator_dynprm + id * mjNDYN;
  if (prm[MOTOR_PRM_MAGIC] != MJR_MAGIC) return 0;
  return motor_rate(prm, d->act[m->actuator_actadr[id]], d->ctrl[id]);
}

mjtNum mjrotor_act_gain(const mjModel* m, const mjData* d, int id) {
  int adr = m->actuator_actadr[id];
  return adr >= 0 ? d->act[adr] : 0;
}

static void quat2mat(mjtNum* R, const mjtNum* q) {
  mjtNum w = q[0], x = q[1], y = q[2], z = q[3];
  mjtNum n = w * w + x * x + y * y + z * z;
  mjtNum s = n > 0 ? 2.0 / n : 0;
  R[0] = 1 - s * (y * y + z * z); R[1] = s * (x * y - w * z); R[2] = s * (x * z + w * y);
  R[3] = s * (x * y + w * z); R[4] = 1 - s * (x * x + z * z); R[5] = s * (y * z - w * x);
  R[6] = s * (x * z - w * y); R[7] = s * (y * z + w * x); R[8] = 1 - s * (x * x + y * y);
}

static void cross(mjtNum* out, const mjtNum* a, const mjtNum* b) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* 0, 1, 2: the step's start, middle and end, from the step start time in userdata[0] */
static int rk_stage(const mjModel* m, const mjData* d) {
  mjtNum h = m->opt.timestep;
  if (m->nuserdata < 1 || !(h > 0)) return 0;
  mjtNum s = floor((d->time - d->userdata[0]) / (0.5 * h) + 0.5);
  return s < 0 ? 0 : (s > 2 ? 2 : (int)s);
}

void mjrotor_passive(const mjModel* m, mjData* d) {
  const mjtNum* blk = find_block(m);
  if (!blk) return;
  int nveh = (int)blk[1];
  int has_ground = blk[2] != 0;
  mjtNum ground_z = blk[3];
  int stage = rk_stage(m, d);
  const mjtNum* v = blk + BLOCK_HEADER;
  for (int k = 0; k < nveh; k++) {
    int nrot = (int)v[V_NROTOR], act0 = (int)v[V_ACT0], wadr = (int)v[V_WIND];
    int mode = (int)v[V_MODE], flags = (int)v[V_FLAGS];
    const mjtNum* qpos = d->qpos + (int)v[V_QPOSADR];
    const mjtNum* qvel = d->qvel + (int)v[V_DOFADR];
    const mjtNum* wb = qvel + 3; /* omega^B */
    mjtNum R[9];
    quat2mat(R, qpos + 3);
    /* the air's velocity at the vehicle (E-frame), shear scaled by height */
    mjtNum wind[3] = {0, 0, 0};
    if (wadr > 0) {
      const mjtNum* w = d->userdata + wadr + 3 * stage;
      mjtNum scale = 1;
      if (v[V_SHEAR] != 0) {
        mjtNum z = qpos[2] - (has_ground ? ground_z : 0);
        mjtNum zmin = 0.01 * v[V_SHEAR_Z];
        scale = pow((z > zmin ? z : zmin) / v[V_SHEAR_Z], v[V_SHEAR]);
      }
      for (int j = 0; j < 3; j++) wind[j] = scale * w[j];
    }
    mjtNum rel[3] = {qvel[0] - wind[0], qvel[1] - wind[1], qvel[2] - wind[2]};
    mjtNum va[3]; /* air-relative velocity of the COG, body frame: R^T (xi_dot - w) */
    for (int j = 0; j < 3; j++) va[j] = R[j] * rel[0] + R[3 + j] * rel[1] + R[6 + j] * rel[2];
    mjtNum F[3] = {0, 0, 0}, T[3] = {0, 0, 0}, H[3] = {0, 0, 0};
    const mjtNum* r = v + VEH_HEADER;
    for (int i = 0; i < nrot; i++, r += ROTOR_SIZE) {
      int aid = act0 + i;
      mjtNum w, w2, wdot = 0;
      if (mode == MODE_DIRECT) {
        w2 = d->ctrl[aid] > 0 ? d->ctrl[aid] : 0;
        w = sqrt(w2);
      } else if (mode == MODE_OMEGA) {
        mjtNum a = d->act[m->actuator_actadr[aid]];
        w = a > 0 ? a : 0;
        w2 = w * w;
        wdot = motor_rate(m->actuator_dynprm + aid * mjNDYN, a, d->ctrl[aid]);
      } else {
        mjtNum a = d->act[m->actuator_actadr[aid]];
        w2 = a > 0 ? a : 0;
        w = sqrt(w2);
      }
      const mjtNum* pos = r + R_POS;
      const mjtNum* ax = r + R_AXIS;
      mjtNum P = r[R_SPIN], J = r[R_J];
      if (flags & F_GYRO) { /* angular momentum of the rotor, J s w a with s = -P (eq. 10) */
        for (int j = 0; j < 3; j++) H[j] -= P * J * w * ax[j];
      }
      if (flags & F_REACTION) { /* reaction of the torque that spins the rotor up: +P J w_dot a */
        for (int j = 0; j < 3; j++) T[j] += P * J * wdot * ax[j];
      }
      mjtNum f[3] = {0, 0, 0}, mflap[3] = {0, 0, 0};
      if (flags & F_AERO) {
        mjtNum spin[3], vi[3], vxa[3];
        cross(spin, wb, pos); /* hub velocity v_i = v_a + omega^B x r_i */
        for (int j = 0; j < 3; j++) vi[j] = va[j] + spin[j];
        mjtNum axial = vi[0] * ax[0] + vi[1] * ax[1] + vi[2] * ax[2];
        mjtNum vp[3] = {vi[0] - axial * ax[0], vi[1] - axial * ax[1], vi[2] - axial * ax[2]};
        mjtNum vp2 = vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2];
        mjtNum kd = r[R_KD], kz = r[R_KZ], kh = r[R_KH], kflap = r[R_KFLAP];
        /* H = -w diag(k_d, k_d, k_z) v (rotor frame); lift k_h |v_perp|^2 along the axis */
        for (int j = 0; j < 3; j++) f[j] += -w * (kd * vp[j] + kz * axial * ax[j]) + kh * vp2 * ax[j];
        cross(vxa, vi, ax); /* flapping moment -k_flap w (v_i x a_i) */
        for (int j = 0; j < 3; j++) mflap[j] = -kflap * w * vxa[j];
      }
      if ((flags & F_GROUND) && has_ground) { /* Cheeseman-Bennett T/T_inf = 1/(1 - (R/4z)^2) */
        mjtNum radius = r[R_RADIUS];
        mjtNum z = qpos[2] + R[6] * pos[0] + R[7] * pos[1] + R[8] * pos[2] - ground_z;
        mjtNum zmin = 0.5 * radius; /* bounded: at most 4/3 at z <= R/2 */
        if (z < zmin) z = zmin;
        mjtNum ratio = radius / (4 * z);
        mjtNum extra = r[R_B] * w2 * (1.0 / (1.0 - ratio * ratio) - 1.0);
        for (int j = 0; j < 3; j++) f[j] += extra * ax[j];
      }
      mjtNum rf[3];
      cross(rf, pos, f);
      for (int j = 0; j < 3; j++) {
        F[j] += f[j];
        T[j] += rf[j] + mflap[j];
      }
    }
    if (flags & F_GYRO) { /* tau = -omega^B x H (eq. 10) */
      mjtNum g[3];
      cross(g, wb, H);
      for (int j = 0; j < 3; j++) T[j] -= g[j];
    }
    if (flags & F_DRAG) {
      const mjtNum* cl = v + V_CLIN;
      const mjtNum* ca = v + V_CANG;
      const mjtNum* cq = v + V_CQUAD;
      mjtNum speed = sqrt(va[0] * va[0] + va[1] * va[1] + va[2] * va[2]);
      for (int j = 0; j < 3; j++) {
        F[j] -= (cl[j] + speed * cq[j]) * va[j];
        T[j] -= ca[j] * wb[j];
      }
    }
    mjtNum* out = d->qfrc_passive + (int)v[V_DOFADR];
    for (int j = 0; j < 3; j++) out[j] += R[3 * j] * F[0] + R[3 * j + 1] * F[1] + R[3 * j + 2] * F[2];
    for (int j = 0; j < 3; j++) out[3 + j] += T[j];
    v = r;
  }
}
