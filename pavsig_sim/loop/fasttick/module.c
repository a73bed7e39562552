/* The module pavsig_sim.loop._fasttick: its types (Kernel, Trial, Rows) and helpers. */
#include "fasttick.h"

#include <stddef.h>
#include <string.h>

#ifndef PAVSIG_SOURCE_HASH
#define PAVSIG_SOURCE_HASH ""
#endif

static PyObject *mod_format_g10(PyObject *self, PyObject *arg)
{
    (void)self;
    double x = PyFloat_AsDouble(arg);
    if (x == -1.0 && PyErr_Occurred()) return NULL;
    char buf[32];
    int n = format_g10(x, buf);
    if (n < 0) return NULL;
    return PyUnicode_FromStringAndSize(buf, n);
}

static PyObject *mod_fields(PyObject *self, PyObject *Py_UNUSED(ignored))
{
    (void)self;
    return rows_fields();
}

static PyObject *mod_callbacks(PyObject *self, PyObject *Py_UNUSED(ignored))
{
    (void)self;
    return callback_addresses(pavsig_begin, pavsig_pre_solve, pavsig_separate);
}

static PyObject *mod_layout(PyObject *self, PyObject *Py_UNUSED(ignored))
{
    (void)self;
    return Py_BuildValue("{s:n,s:n,s:n,s:n}", "cpVect", (Py_ssize_t)sizeof(cpVect),
                         "cpContactPointSet", (Py_ssize_t)sizeof(cpContactPointSet),
                         "cpContactPointSet.normal",
                         (Py_ssize_t)offsetof(cpContactPointSet, normal),
                         "cpContactPointSet.points",
                         (Py_ssize_t)offsetof(cpContactPointSet, points));
}

static PyMethodDef module_methods[] = {
    {"format_g10", mod_format_g10, METH_O, "'%.10g' % x, as the compiled rows format it."},
    {"velocity_goal", twin_velocity_goal, METH_VARARGS,
     "velocity_goal(present, v, (lo, hi, cap), horizon_s, ticks_per_s_per_unit, at_limit): "
     "(goal, speed), core.motion.velocity_goal as the compiled tick computes it."},
    {"ramp_velocity", twin_ramp_velocity, METH_VARARGS,
     "ramp_velocity((t0, t1, v0, v1), t_s): (velocity, max(1, round(abs(velocity)))), "
     "operators.human.ramp_velocity as the compiled tick computes it."},
    {"signed_load", twin_signed_load, METH_VARARGS,
     "signed_load(err_rad, impulse, load_per_impulse, max_units): the compiled read's load."},
    {"fields", mod_fields, METH_NOARGS, "(name, kind) of every field a compiled row holds."},
    {"callbacks", mod_callbacks, METH_NOARGS,
     "Addresses of the compiled Chipmunk collision callbacks (begin, pre_solve, separate)."},
    {"layout", mod_layout, METH_NOARGS,
     "Sizes and offsets of the Chipmunk structs as compiled here (checked against cffi's)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT, "_fasttick",
    "The compiled trial loop (see pavsig_sim/loop/fast.py).", -1, module_methods,
};

PyMODINIT_FUNC PyInit__fasttick(void)
{
    if (PyType_Ready(&KernelType) < 0 || PyType_Ready(&TrialType) < 0 ||
        PyType_Ready(&RowsType) < 0 || PyType_Ready(&SignallerTwinType) < 0 ||
        PyType_Ready(&AutomotionTwinType) < 0 || PyType_Ready(&PlantTwinType) < 0 ||
        PyType_Ready(&LookaheadTwinType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&moduledef);
    if (m == NULL) return NULL;
    if (PyModule_AddObjectRef(m, "Kernel", (PyObject *)&KernelType) < 0 ||
        PyModule_AddObjectRef(m, "Trial", (PyObject *)&TrialType) < 0 ||
        PyModule_AddObjectRef(m, "Rows", (PyObject *)&RowsType) < 0 ||
        PyModule_AddObjectRef(m, "SignallerTwin", (PyObject *)&SignallerTwinType) < 0 ||
        PyModule_AddObjectRef(m, "AutomotionTwin", (PyObject *)&AutomotionTwinType) < 0 ||
        PyModule_AddObjectRef(m, "PlantTwin", (PyObject *)&PlantTwinType) < 0 ||
        PyModule_AddObjectRef(m, "LookaheadTwin", (PyObject *)&LookaheadTwinType) < 0 ||
        PyModule_AddStringConstant(m, "SOURCE_HASH", PAVSIG_SOURCE_HASH) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
