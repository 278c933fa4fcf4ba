/*
 * Floating3R's step kernel, compiled: the per-step work of Floating3REnv in one call.
 *
 * This is a transcription of the Python kernel in f3r_env/kernel.py (which is the definition,
 * built on the float cores of f3r_env/geometry.py); tests/test_kernel.py checks that the two agree
 * on random and edge-case states: float32 observations within 1 ulp, quantities within 8 ulp (the
 * norms round differently in Python's math.hypot and C's hypot). It is optional: without a C compiler the package
 * installs without it and the env runs the Python kernel.
 *
 * It needs no MuJoCo headers: MuJoCo's functions arrive as addresses (from ctypes, in the very
 * libmujoco the Python bindings loaded), mjModel / mjData as opaque pointers, and the arrays it
 * reads and writes as addresses of the numpy views into mjData that the env holds. Only the
 * functions' signatures are assumed, which MuJoCo keeps stable. MuJoCo errors (mju_error, e.g. an
 * exhausted arena) are not expected from this small contact-free model's mj_step; the Python kernel
 * (kernel="python") runs the same through the bindings, which turn them into exceptions.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef void (*model_data_fn)(const void *model, void *data);
typedef void (*object_velocity_fn)(const void *model, const void *data, int objtype, int objid,
                                   double *result, int flg_local);

enum { N_OBS = 18, N_QUANTITIES = 10 };
#define KERNEL_INTERFACE 1  /* f3r_env.kernel.COMPILED_INTERFACE: change both with the interface */

typedef struct {
    PyObject_HEAD
    const void *model;
    void *data;
    model_data_fn step, kinematics, com_pos, com_vel;
    object_velocity_fn object_velocity;
    int frame_skip, site_type, site_id;
    double *ctrl, *qpos, *qvel;  /* 3, 10 and 9 values */
    const double *camera_pos, *camera_rot;  /* site_xpos / site_xmat of the camera site: 3 and 9 */
    const double *target;  /* 6: position [m] and velocity [m/s], earth frame */
    float *observation;  /* 18: the last healthy observation */
    float *latest;  /* 18: the observation of the last observe(True), healthy or not */
    double rate_limit, velocity_limit, rate_distance_floor, e3_floor;
    PyObject *owners;  /* keeps alive whatever owns the memory above */
} Kernel;

/* Kinematics of the current state, then the 10 quantities into q and the observation into
   `observation` if the state is healthy, and with `always` also into `latest`; returns whether the
   state is healthy. */
static int
observe(Kernel *k, double q[N_QUANTITIES], int always)
{
    double velocity[6];
    k->kinematics(k->model, k->data);
    k->com_pos(k->model, k->data);
    k->com_vel(k->model, k->data);
    k->object_velocity(k->model, k->data, k->site_type, k->site_id, velocity, 1);
    const double w0 = velocity[0], w1 = velocity[1], w2 = velocity[2];
    const double v0 = velocity[3], v1 = velocity[4], v2 = velocity[5];
    const double *r = k->camera_rot, *p = k->camera_pos, *t = k->target;

    /* geometry.camera_vector: e = R^T (d - p); the target's velocity R^T d_dot */
    const double dx = t[0] - p[0], dy = t[1] - p[1], dz = t[2] - p[2];
    const double e1 = r[0] * dx + r[3] * dy + r[6] * dz;
    const double e2 = r[1] * dx + r[4] * dy + r[7] * dz;
    const double e3 = r[2] * dx + r[5] * dy + r[8] * dz;
    const double t0 = r[0] * t[3] + r[3] * t[4] + r[6] * t[5];
    const double t1 = r[1] * t[3] + r[4] * t[4] + r[7] * t[5];
    const double t2 = r[2] * t[3] + r[5] * t[4] + r[8] * t[5];

    /* geometry.sight */
    const double norm = hypot(hypot(e1, e2), e3);
    double u1 = 0.0, u2 = 0.0, u3 = 1.0;
    if (norm != 0.0) {
        u1 = e1 / norm;
        u2 = e2 / norm;
        u3 = e3 / norm;
    }
    /* geometry.sight_rate of d/dt R^T (d - p) = R^T d_dot - R^T p_dot - omega x e */
    const double ed1 = t0 - v0 - (w1 * e3 - w2 * e2);
    const double ed2 = t1 - v1 - (w2 * e1 - w0 * e3);
    const double ed3 = t2 - v2 - (w0 * e2 - w1 * e1);
    double r1 = 0.0, r2 = 0.0, r3 = 0.0;
    if (norm != 0.0) {
        const double floored = norm > k->rate_distance_floor ? norm : k->rate_distance_floor;
        const double along = u1 * ed1 + u2 * ed2 + u3 * ed3;
        r1 = (ed1 - u1 * along) / floored;
        r2 = (ed2 - u2 * along) / floored;
        r3 = (ed3 - u3 * along) / floored;
    }

    /* health: finite state, every generalized velocity within the limit, a finite rate */
    const double *qv = k->qvel;
    double sum = 0.0, low = qv[0], high = qv[0];
    for (int i = 0; i < 9; i++) {
        sum += qv[i];
        low = qv[i] < low ? qv[i] : low;
        high = qv[i] > high ? qv[i] : high;
    }
    const int healthy = isfinite(e1 + e2 + e3 + sum) && fabs(r1) + fabs(r2) + fabs(r3) < k->rate_limit
                        && -k->velocity_limit <= low && high <= k->velocity_limit;

    q[0] = e1; q[1] = e2; q[2] = e3; q[3] = u1; q[4] = u2; q[5] = u3;
    /* geometry.tangents */
    const double floor = k->e3_floor * norm;
    double e3_used = e3;
    if (fabs(e3_used) < floor)
        e3_used = copysign(floor, e3_used);
    q[6] = e3_used == 0.0 ? 0.0 : e1 / e3_used;
    q[7] = e3_used == 0.0 ? 0.0 : e2 / e3_used;
    q[8] = atan2(hypot(e1, e2), e3);  /* geometry.pointing_angle */
    q[9] = u3 > 0.0 ? 2.0 * (u1 * u1 + u2 * u2) / (1.0 + u3) : 2.0 * (1.0 - u3);  /* geometry.pointing_cost */

    if (!healthy && !always)
        return 0;
    const double q7 = k->qpos[7], q8 = k->qpos[8], q9 = k->qpos[9];
    const double values[N_OBS] = {u1, u2, u3, r1, r2, r3, sin(q7), sin(q8), sin(q9), cos(q7), cos(q8), cos(q9),
                                  qv[6], qv[7], qv[8], qv[3], qv[4], qv[5]};
    /* IEC 60559 conversion (C Annex F): rounds to nearest, +-inf beyond float32's range, as numpy's cast */
    float *destination = healthy ? k->observation : k->latest;
    for (int i = 0; i < N_OBS; i++)
        destination[i] = (float)values[i];
    if (healthy && always)
        memcpy(k->latest, k->observation, sizeof(float) * N_OBS);
    return healthy;
}

static int
check_ready(const Kernel *k)
{
    if (k->step == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Kernel used before __init__");
        return -1;
    }
    return 0;
}

static PyObject *
quantities_tuple(const double q[N_QUANTITIES])
{
    PyObject *result = PyTuple_New(N_QUANTITIES);
    if (result == NULL)
        return NULL;
    for (int i = 0; i < N_QUANTITIES; i++) {
        PyObject *value = PyFloat_FromDouble(q[i]);
        if (value == NULL) {
            Py_DECREF(result);
            return NULL;
        }
        PyTuple_SET_ITEM(result, i, value);
    }
    return result;
}

/* observe(): the quantities if healthy, else None; observe(True): (healthy, quantities) */
static PyObject *
kernel_observe(Kernel *k, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs > 1) {
        PyErr_SetString(PyExc_TypeError, "observe takes at most 1 argument (always)");
        return NULL;
    }
    if (check_ready(k) < 0)
        return NULL;
    const int always = nargs == 1 ? PyObject_IsTrue(args[0]) : 0;
    if (always < 0)
        return NULL;
    double q[N_QUANTITIES];
    const int healthy = observe(k, q, always);
    if (!always) {
        if (!healthy)
            Py_RETURN_NONE;
        return quantities_tuple(q);
    }
    PyObject *quantities = quantities_tuple(q);
    if (quantities == NULL)
        return NULL;
    return Py_BuildValue("(NN)", PyBool_FromLong(healthy), quantities);
}

static int
read_action(const Kernel *k, PyObject *const *args, Py_ssize_t nargs, double action[3])
{
    if (check_ready(k) < 0)
        return -1;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "advance/step take 3 floats (the clipped action)");
        return -1;
    }
    for (int i = 0; i < 3; i++) {
        action[i] = PyFloat_AsDouble(args[i]);
        if (action[i] == -1.0 && PyErr_Occurred())
            return -1;
    }
    return 0;
}

static void
advance(Kernel *k, const double action[3])
{
    k->ctrl[0] = action[0];
    k->ctrl[1] = action[1];
    k->ctrl[2] = action[2];
    Py_BEGIN_ALLOW_THREADS
    for (int i = 0; i < k->frame_skip; i++)
        k->step(k->model, k->data);
    Py_END_ALLOW_THREADS
}

static PyObject *
kernel_advance(Kernel *k, PyObject *const *args, Py_ssize_t nargs)
{
    double action[3];
    if (read_action(k, args, nargs, action) < 0)
        return NULL;
    advance(k, action);
    Py_RETURN_NONE;
}

static PyObject *
kernel_step(Kernel *k, PyObject *const *args, Py_ssize_t nargs)
{
    double action[3];
    if (read_action(k, args, nargs, action) < 0)
        return NULL;
    advance(k, action);
    double q[N_QUANTITIES];
    if (!observe(k, q, 0))
        Py_RETURN_NONE;
    return quantities_tuple(q);
}

static int
kernel_init(Kernel *k, PyObject *args, PyObject *kwds)
{
    unsigned long long model, data, fn[5], ctrl, qpos, qvel, camera_pos, camera_rot, target, observation, latest;
    PyObject *owners;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Kernel takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "KK(KKKKK)iiiKKKKKKKKddddO", &model, &data, &fn[0], &fn[1], &fn[2], &fn[3],
                          &fn[4], &k->frame_skip, &k->site_type, &k->site_id, &ctrl, &qpos, &qvel, &camera_pos,
                          &camera_rot, &target, &observation, &latest, &k->rate_limit, &k->velocity_limit,
                          &k->rate_distance_floor, &k->e3_floor, &owners))
        return -1;
    k->model = (const void *)(uintptr_t)model;
    k->data = (void *)(uintptr_t)data;
    k->step = (model_data_fn)(uintptr_t)fn[0];
    k->kinematics = (model_data_fn)(uintptr_t)fn[1];
    k->com_pos = (model_data_fn)(uintptr_t)fn[2];
    k->com_vel = (model_data_fn)(uintptr_t)fn[3];
    k->object_velocity = (object_velocity_fn)(uintptr_t)fn[4];
    k->ctrl = (double *)(uintptr_t)ctrl;
    k->qpos = (double *)(uintptr_t)qpos;
    k->qvel = (double *)(uintptr_t)qvel;
    k->camera_pos = (const double *)(uintptr_t)camera_pos;
    k->camera_rot = (const double *)(uintptr_t)camera_rot;
    k->target = (const double *)(uintptr_t)target;
    k->observation = (float *)(uintptr_t)observation;
    k->latest = (float *)(uintptr_t)latest;
    Py_XSETREF(k->owners, Py_NewRef(owners));
    return 0;
}

static void
kernel_dealloc(Kernel *k)
{
    Py_XDECREF(k->owners);
    Py_TYPE(k)->tp_free((PyObject *)k);
}

static PyMethodDef kernel_methods[] = {
    {"observe", (PyCFunction)(void (*)(void))kernel_observe, METH_FASTCALL,
     "observe(always=False): kinematics of the current state, then the observation; the quantities if "
     "healthy, else None; with always=True (healthy, quantities)."},
    {"advance", (PyCFunction)(void (*)(void))kernel_advance, METH_FASTCALL,
     "advance(a0, a1, a2): write the control, then frame_skip MuJoCo steps."},
    {"step", (PyCFunction)(void (*)(void))kernel_step, METH_FASTCALL,
     "step(a0, a1, a2): advance, then observe()."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "f3r_env._kernel.Kernel",
    .tp_doc = "The compiled step kernel (see f3r_env.kernel).",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)kernel_init,
    .tp_dealloc = (destructor)kernel_dealloc,
    .tp_methods = kernel_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_kernel",
    .m_doc = "Floating3R's compiled step kernel (optional).",
    .m_size = -1,
};

PyMODINIT_FUNC
PyInit__kernel(void)
{
    if (PyType_Ready(&KernelType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    /* the Python side refuses a build of another interface (a stale build left in place) */
    if (PyModule_AddIntConstant(m, "INTERFACE", KERNEL_INTERFACE) < 0
        || PyModule_AddObjectRef(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
