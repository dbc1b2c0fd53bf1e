#!/usr/bin/env python3
"""Deterministic fuzzer of the FMI 2.0 co-simulation C API of any FMU, through ctypes on the
real shared library.

    python fmi_fuzz.py FMU.fmu [--seed S] [--calls N] [--json OUT] [--saturating-inputs] [--trace]

Random sequences of FMI calls in random states with random arguments: NULL pointers, unknown
and wrong-type value references, array lengths smaller than the buffers (never larger: that
would be undefined behaviour of the caller), NaN/±Inf/huge values, out-of-range
Integer/Enumeration values, bad times and step sizes, FMU states got, set, freed, serialized
into short buffers, deserialized from valid, corrupted, truncated and random bytes, bad
instantiate arguments, unknown log categories, unsupported functions.

An oracle written from the FMI 2.0 standard (co-simulation state machine, §4.2.4) follows the
instance's state and judges every call:
  * every status is one of fmi2OK..fmi2Fatal, and never fmi2Fatal (the FMU has no reason to
    fail fatally on any of these calls);
  * a call that is illegal in the current state, or has a NULL pointer with n > 0, an unknown
    value reference, a wrong type, a non-finite Real, a value outside the declared min/max, a
    bad time, ... returns fmi2Error;
  * a well-formed call in a legal state on an untouched model returns fmi2OK/fmi2Warning;
  * every fmi2Error/fmi2Fatal came with a log message of the same status (calls on a NULL
    instance excepted: there is no logger to use), of a declared category and the instance's
    name;
  * getters write nothing past n and return finite values and proper Booleans;
  * after fmi2Error the instance is in the error state, and fmi2Reset brings it back: a probe
    (reset, setup, initialization, steps, getters, terminate) must then pass.
The oracle's view of the state follows the calls (fmi2Error -> error state, fmi2Terminate ->
terminated, fmi2SetFMUstate -> the state's saved state, ...). Crashes are detected by the
caller, which runs this script in a subprocess.

Prints a JSON summary (calls, distinct call bigrams, misuse cases hit per kind, violations);
exit status 0 when there was no violation, 1 otherwise.
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import json
import math
import os
import random
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2StepFinishedTYPE,
)
from fmpy.logging import addLoggerProxy

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS = ["fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"]

# Oracle states (FMI 2.0 §4.2.4). In "error" the same calls as in "terminated" are allowed except
# fmi2Terminate (not allowed in either) and the fmi2Get*Status functions (only in stepComplete,
# stepInProgress, stepFailed and terminated).
I, N, C, F, T, E, X = ("instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error",
                       "fatal")
LIVE = {I, N, C, F, T, E}
GET = {N, C, F, T, E}
SET = {I, N, C}
ALLOWED = {
    "fmi2SetDebugLogging": LIVE, "fmi2SetupExperiment": {I}, "fmi2EnterInitializationMode": {I},
    "fmi2ExitInitializationMode": {N}, "fmi2Terminate": {C, F}, "fmi2Reset": LIVE,
    "fmi2GetReal": GET, "fmi2GetInteger": GET, "fmi2GetBoolean": GET, "fmi2GetString": GET,
    "fmi2SetReal": SET, "fmi2SetInteger": SET, "fmi2SetBoolean": SET, "fmi2SetString": SET,
    "fmi2GetFMUstate": LIVE, "fmi2SetFMUstate": LIVE, "fmi2FreeFMUstate": LIVE,
    "fmi2SerializedFMUstateSize": LIVE, "fmi2SerializeFMUstate": LIVE, "fmi2DeSerializeFMUstate": LIVE,
    "fmi2GetDirectionalDerivative": GET, "fmi2SetRealInputDerivatives": SET,
    "fmi2GetRealOutputDerivatives": {C, F, T, E}, "fmi2DoStep": {C}, "fmi2CancelStep": set(),
    "fmi2GetStatus": {C, F, T}, "fmi2GetRealStatus": {C, F, T}, "fmi2GetIntegerStatus": {C, F, T},
    "fmi2GetBooleanStatus": {C, F, T}, "fmi2GetStringStatus": {C, F, T},
}
# FMI 2.0 §4.2.4: allowed in terminated, not in the error state
STATUS_FUNCTIONS = {"fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
                    "fmi2GetStringStatus"}
ME_FUNCTIONS = ["fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
                "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives",
                "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates"]

# Expectations
E_OK = "ok"        # fmi2OK or fmi2Warning
E_ERROR = "error"  # fmi2Error
E_ANY = "any"      # any status but fmi2Fatal
E_QUERY = "query"  # fmi2OK, fmi2Warning or fmi2Discard

MAX_STEP = 0.05  # largest regular communication step: bounds the run time


class Snapshot:
    """The oracle's record of what an FMU state (or its serialized bytes) holds."""

    def __init__(self, inst):
        self.state, self.t, self.tainted = inst.state, inst.t, inst.tainted
        self.setup_done, self.stop = inst.setup_done, inst.stop


class Instance:
    def __init__(self, handle, name):
        self.c = handle
        self.name = name
        self.state = I
        self.t = 0.0
        self.stop = None
        self.tainted = False  # parameters or state set to arbitrary values: any outcome is fine
        self.setup_done = False
        self.states: list[tuple[c_void_p, Snapshot]] = []  # live FMU states


class Fuzzer:
    def __init__(self, fmu_path, seed, verbose=False, saturating_inputs=False):
        self.rng = random.Random(seed)
        self.saturating_inputs = saturating_inputs
        self.verbose = verbose
        self.trace = False
        self.md = read_model_description(str(fmu_path))
        self.unzipdir = extract(str(fmu_path), unzipdir=tempfile.mkdtemp(prefix="fmi-fuzz-"))
        ident = self.md.coSimulation.modelIdentifier
        self.lib = ctypes.CDLL(os.path.join(self.unzipdir, "binaries", "linux64", ident + ".so"))
        self.resource_uri = "file://" + os.path.join(self.unzipdir, "resources")
        self.guid = self.md.guid.encode()
        self._declare()
        self.vars = list(self.md.modelVariables)
        self.by_vr = {}
        for v in self.vars:
            self.by_vr.setdefault((v.type if v.type != "Enumeration" else "Integer", v.valueReference), v)
        self.all_vrs = sorted({v.valueReference for v in self.vars})
        self.unknown_vrs = self._unknown_vrs()
        self.reals = [v for v in self.vars if v.type == "Real"]
        self.real_outputs = [v for v in self.reals if v.causality == "output"]
        self.ints = [v for v in self.vars if v.type in ("Integer", "Enumeration")]
        self.bools = [v for v in self.vars if v.type == "Boolean"]
        self.strings = [v for v in self.vars if v.type == "String"]
        self.categories = [c.name for c in self.md.logCategories] if self.md.logCategories else []
        self.enum_items = self._enum_items(fmu_path)
        # logging
        self.logs: list[tuple[int, str, str, str]] = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = self._callbacks()
        # statistics
        self.calls = 0
        self.sequence: list[str] = []
        self.bigrams: set[tuple[str, str]] = set()
        self.trigrams: set[tuple[str, str, str]] = set()
        self.call_state_pairs: set[tuple[str, str]] = set()
        self.misuse = collections.Counter()
        self.status_counts = collections.Counter()
        self.violations: list[str] = []
        self.blobs: list[tuple[bytes, Snapshot]] = []
        self.episodes = 0
        self.probes = 0
        self.max_call_s = (0.0, "")
        self.n_inst = 0

    # ---- setup -------------------------------------------------------------------------
    def _unknown_vrs(self):
        used = set(self.all_vrs)
        cands = [max(used) + 1, 0xFFFFFFFF, 0x7FFFFFFF, 1 << 20]
        cands += [v + 1 for v in self.all_vrs if v + 1 not in used][:5]
        cands += [v - 1 for v in self.all_vrs if v > 0 and v - 1 not in used][:5]
        return sorted({c for c in cands if c not in used and 0 <= c <= 0xFFFFFFFF})

    def _enum_items(self, fmu_path):
        """Number of items of each Enumeration variable (by name), from the XML."""
        import zipfile
        out = {}
        with zipfile.ZipFile(fmu_path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
        types = {}
        for st in root.iter("SimpleType"):
            e = st.find("Enumeration")
            if e is not None:
                types[st.get("name")] = len(e.findall("Item"))
        for sv in root.iter("ScalarVariable"):
            e = sv.find("Enumeration")
            if e is not None:
                out[sv.get("name")] = types.get(e.get("declaredType"), 0)
        return out

    def _declare(self):
        L = self.lib
        vp, sz, i = c_void_p, c_size_t, c_int
        pu, pd, pi, ps, pv = POINTER(c_uint), POINTER(c_double), POINTER(c_int), POINTER(c_char_p), POINTER(c_void_p)
        sigs = {
            "fmi2GetTypesPlatform": (c_char_p, []), "fmi2GetVersion": (c_char_p, []),
            "fmi2SetDebugLogging": (i, [vp, i, sz, ps]),
            "fmi2Instantiate": (vp, [c_char_p, i, c_char_p, c_char_p, vp, i, i]),
            "fmi2FreeInstance": (None, [vp]),
            "fmi2SetupExperiment": (i, [vp, i, c_double, c_double, i, c_double]),
            "fmi2EnterInitializationMode": (i, [vp]), "fmi2ExitInitializationMode": (i, [vp]),
            "fmi2Terminate": (i, [vp]), "fmi2Reset": (i, [vp]),
            "fmi2GetReal": (i, [vp, pu, sz, pd]), "fmi2GetInteger": (i, [vp, pu, sz, pi]),
            "fmi2GetBoolean": (i, [vp, pu, sz, pi]), "fmi2GetString": (i, [vp, pu, sz, ps]),
            "fmi2SetReal": (i, [vp, pu, sz, pd]), "fmi2SetInteger": (i, [vp, pu, sz, pi]),
            "fmi2SetBoolean": (i, [vp, pu, sz, pi]), "fmi2SetString": (i, [vp, pu, sz, ps]),
            "fmi2GetFMUstate": (i, [vp, pv]), "fmi2SetFMUstate": (i, [vp, vp]), "fmi2FreeFMUstate": (i, [vp, pv]),
            "fmi2SerializedFMUstateSize": (i, [vp, vp, POINTER(c_size_t)]),
            "fmi2SerializeFMUstate": (i, [vp, vp, vp, sz]), "fmi2DeSerializeFMUstate": (i, [vp, vp, sz, pv]),
            "fmi2GetDirectionalDerivative": (i, [vp, pu, sz, pu, sz, pd, pd]),
            "fmi2SetRealInputDerivatives": (i, [vp, pu, sz, pi, pd]),
            "fmi2GetRealOutputDerivatives": (i, [vp, pu, sz, pi, pd]),
            "fmi2DoStep": (i, [vp, c_double, c_double, i]), "fmi2CancelStep": (i, [vp]),
            "fmi2GetStatus": (i, [vp, i, pi]), "fmi2GetRealStatus": (i, [vp, i, pd]),
            "fmi2GetIntegerStatus": (i, [vp, i, pi]), "fmi2GetBooleanStatus": (i, [vp, i, pi]),
            "fmi2GetStringStatus": (i, [vp, i, ps]),
            "fmi2EnterEventMode": (i, [vp]), "fmi2NewDiscreteStates": (i, [vp, vp]),
            "fmi2EnterContinuousTimeMode": (i, [vp]), "fmi2CompletedIntegratorStep": (i, [vp, i, pi, pi]),
            "fmi2SetTime": (i, [vp, c_double]), "fmi2SetContinuousStates": (i, [vp, pd, sz]),
            "fmi2GetDerivatives": (i, [vp, pd, sz]), "fmi2GetEventIndicators": (i, [vp, pd, sz]),
            "fmi2GetContinuousStates": (i, [vp, pd, sz]), "fmi2GetNominalsOfContinuousStates": (i, [vp, pd, sz]),
        }
        self.f = {}
        for name, (res, args) in sigs.items():
            fn = getattr(L, name)
            fn.restype, fn.argtypes = res, args
            self.f[name] = fn

    def _callbacks(self, with_logger=True):
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger if with_logger else fmi2CallbackLoggerTYPE(0)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
        cb.stepFinished = fmi2StepFinishedTYPE(0)
        cb.componentEnvironment = None
        if with_logger:
            addLoggerProxy(byref(cb))
        return cb

    def _log(self, env, name, status, category, message):
        self.logs.append((status, (category or b"").decode(errors="replace"), (name or b"").decode(errors="replace"),
                          (message or b"").decode(errors="replace")))

    # ---- bookkeeping -------------------------------------------------------------------
    def violation(self, msg):
        ctx = " <- ".join(reversed(self.sequence[-6:]))
        self.violations.append(f"{msg}  [last calls: {ctx}]")
        if self.verbose:
            print("VIOLATION", self.violations[-1], file=sys.stderr)

    def record(self, name, inst):
        self.calls += 1
        if self.sequence:
            self.bigrams.add((self.sequence[-1], name))
        if len(self.sequence) >= 2:
            self.trigrams.add((self.sequence[-2], self.sequence[-1], name))
        self.sequence.append(name)
        if len(self.sequence) > 64:
            del self.sequence[:-8]
        if inst is not None:
            self.call_state_pairs.add((name, inst.state))

    def invoke(self, inst, name, args, expect, tags=(), null_component=False, after=None):
        """Runs one FMI call (inst.c replaced by NULL when null_component) and judges it."""
        if inst is not None and inst.state == X:
            return None
        if inst is not None and not null_component and inst.state not in ALLOWED.get(name, set()):
            expect, tags = E_ERROR, tuple(tags) + ("illegal_state",)
            if inst.state == E and name in STATUS_FUNCTIONS:
                tags = tags + ("status_in_error_state",)
        if null_component:
            expect, tags = E_ERROR, tuple(tags) + ("null_component",)
        for t in tags:
            self.misuse[t] += 1
        self.logs = []
        self.record(name, inst)
        t0 = time.perf_counter()
        status = self.f[name](None if null_component else inst.c, *args)
        dt = time.perf_counter() - t0
        if dt > self.max_call_s[0]:
            self.max_call_s = (dt, name)
        logs = self.logs
        self.logs = []
        if self.trace:
            shown = [a if isinstance(a, (int, float, bytes, type(None))) else
                     list(a)[:8] if isinstance(a, ctypes.Array) else type(a).__name__ for a in args]
            print(f"{self.calls:6d} {inst.name if inst else '-':10s} {inst.state if inst else '':18s} {name}"
                  f"{tuple(shown)} -> {STATUS[status] if 0 <= status <= 5 else status} {list(tags)}"
                  f" t={inst.t if inst else ''} {[m[3][:100] for m in logs]}", file=sys.stderr)
        self.status_counts[STATUS[status] if 0 <= status <= 5 else str(status)] += 1
        where = f"{name} in state {inst.state if inst else '-'} ({', '.join(tags) or 'regular'})"
        if not (0 <= status <= 4):
            self.violation(f"{where} returned the invalid status {status}")
            return status
        if status == FATAL:
            self.violation(f"{where} returned fmi2Fatal: {logs}")
        elif expect == E_OK and status not in (OK, WARNING):
            self.violation(f"{where} returned {STATUS[status]}, expected fmi2OK/fmi2Warning; log: {logs}")
        elif expect == E_ERROR and status != ERROR:
            self.violation(f"{where} returned {STATUS[status]}, expected fmi2Error")
        elif expect == E_QUERY and status not in (OK, WARNING, DISCARD):
            self.violation(f"{where} returned {STATUS[status]}, expected fmi2OK/Warning/Discard; log: {logs}")
        if status == WARNING and not null_component and not any(s == WARNING for s, *_ in logs):
            # FMI 2.0 §2.1.3: fmi2Warning means the logger was called (also with loggingOn = false).
            self.violation(f"{where} returned fmi2Warning without a warning log message; log: {logs}")
        if status >= ERROR and not null_component and not any(s == status for s, *_ in logs):
            self.violation(f"{where} returned {STATUS[status]} without a log message of that status; log: {logs}")
        self.check_logs(inst, logs, where)
        if inst is not None and not null_component:
            if status == ERROR:
                inst.state = E
            elif status == FATAL:
                inst.state = X
            elif after is not None:
                after(status)
        return status

    def check_logs(self, inst, logs, where):
        for s, cat, name, msg in logs:
            if not 0 <= s <= 4:
                self.violation(f"{where}: log message with invalid status {s}: {msg}")
            if self.categories and cat not in self.categories:
                self.violation(f"{where}: log message of undeclared category '{cat}': {msg}")
            if inst is not None and name != inst.name:
                self.violation(f"{where}: log message for instance '{name}', not '{inst.name}'")
            if not msg:
                self.violation(f"{where}: empty log message")

    # ---- value generators ----------------------------------------------------------------
    def rnd_real(self, v):
        r = self.rng.random()
        start = float(v.start) if v.start is not None else 1.0
        lo = float(v.min) if v.min is not None else None
        hi = float(v.max) if v.max is not None else None
        if r < 0.08:
            return self.rng.choice([math.nan, math.inf, -math.inf, -math.nan])
        if r < 0.20:
            return self.rng.choice([1e300, -1e300, 1.7976931348623157e308, -5e-324, 5e-324, 0.0, -0.0, 1e-300])
        if r < 0.30 and (lo is not None or hi is not None):
            side = self.rng.choice([x for x in (lo, hi) if x is not None])
            return side + self.rng.choice([-1, 1]) * self.rng.choice([1e-9, 1.0, abs(side) * 0.5 + 1])
        if r < 0.45:
            return self.rng.uniform(-1e4, 1e4)
        if lo is not None and hi is not None and r < 0.7:
            return self.rng.uniform(lo, hi)
        return start * (1.0 + self.rng.uniform(-0.2, 0.2)) if start != 0 else self.rng.uniform(-1, 1)

    def real_expectation(self, v, x, inst):
        """(expectation, tags, taints) of setting Real variable v to x in inst's state."""
        tags = []
        settable, why = self.settable(v, inst.state)
        if not settable:
            return E_ERROR, [why], False
        if not math.isfinite(x):
            return E_ERROR, ["non_finite"], False
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        if x < lo or x > hi:
            if v.causality == "input":
                # a finite input outside its declared range is saturated or clamped by the model,
                # with a warning (docs/fmi-design.md#variable-table); a parameter is refused
                return E_OK, ["input_out_of_range"], False
            return E_ERROR, ["out_of_range"], False
        if v.causality == "input":
            if abs(x) > 1e6:
                tags.append("huge_input")
            if self.saturating_inputs:
                return E_OK, tags, False  # documented: finite values are saturated, with a warning
            start = float(v.start) if v.start is not None else None
            if start is not None and abs(x - start) <= 0.2 * abs(start):
                return E_OK, tags, False
            return E_ANY, tags, False  # the FMU may refuse a value outside its (undeclared) range
        return E_ANY, tags, True

    def settable(self, v, state):
        if v.causality == "input":
            return True, ""
        if v.causality == "parameter":
            if v.variability == "fixed" and state == C:
                return False, "fixed_after_init"
            return True, ""
        if v.start is not None and state in (I, N):
            return True, ""  # initial exact/approx: settable before initialization
        return False, "not_settable"

    def pick_vrs(self, pool, kind):
        """A list of value references: mostly of `pool`, sometimes unknown or of another type."""
        n = self.rng.choice([0, 1, 1, 1, 2, 3, 5, 8])
        out, tags = [], set()
        for _ in range(n):
            r = self.rng.random()
            if r < 0.08 and self.unknown_vrs:
                out.append(self.rng.choice(self.unknown_vrs))
                tags.add("unknown_vr")
            elif r < 0.14:
                other = [v for v in self.vars if self.type_of(v) != kind]
                if other:
                    out.append(self.rng.choice(other).valueReference)
                    if (kind, out[-1]) not in self.by_vr:
                        tags.add("wrong_type")
                elif pool:
                    out.append(self.rng.choice(pool).valueReference)
            elif pool:
                out.append(self.rng.choice(pool).valueReference)
            elif self.unknown_vrs:
                out.append(self.rng.choice(self.unknown_vrs))
                tags.add("unknown_vr" if (kind, out[-1]) not in self.by_vr else "wrong_type")
        return out, tags

    @staticmethod
    def type_of(v):
        return "Integer" if v.type == "Enumeration" else v.type

    def var_of(self, kind, vr):
        return self.by_vr.get((kind, vr))

    def arrays(self, vrs, ctype, values=None, extra=None):
        """(vr array, value array, n): buffers one to three longer than n sometimes ('short n')."""
        n = len(vrs)
        pad = extra if extra is not None else (self.rng.choice([0, 0, 1, 3]) if n else 0)
        vr_arr = (c_uint * (n + pad))(*(vrs + [self.rng.choice(self.all_vrs)] * pad))
        if values is None:
            val_arr = (ctype * (n + pad))()
        else:
            val_arr = (ctype * (n + pad))(*(list(values) + [values[0] if values else ctype()] * pad)) \
                if ctype is not c_char_p else (ctype * (n + pad))(*(list(values) + [b"x"] * pad))
        return vr_arr, val_arr, n, pad

    # ---- instantiation -----------------------------------------------------------------
    def instantiate_bad(self):
        """One refused fmi2Instantiate: must return NULL and log an error."""
        kind = self.rng.choice(["null_name", "empty_name", "wrong_guid", "null_guid", "model_exchange",
                                "null_functions", "bad_type"])
        name, typ, guid, fns = b"bad", 1, self.guid, byref(self.callbacks)
        if kind == "null_name":
            name = None
        elif kind == "empty_name":
            name = b""
        elif kind == "wrong_guid":
            guid = b"{00000000-0000-0000-0000-000000000000}"
        elif kind == "null_guid":
            guid = None
        elif kind == "model_exchange":
            typ = 0
        elif kind == "bad_type":
            typ = self.rng.choice([2, -1, 12345])
        elif kind == "null_functions":
            fns = None
        self.misuse["bad_instantiate"] += 1
        self.logs = []
        self.record("fmi2Instantiate", None)
        c = self.f["fmi2Instantiate"](name, typ, guid, self.resource_uri.encode(), fns, 0, 0)
        logs, self.logs = self.logs, []
        if c:
            self.violation(f"fmi2Instantiate({kind}) returned an instance")
            self.f["fmi2FreeInstance"](c)
        elif kind != "null_functions" and not any(s == ERROR for s, *_ in logs):
            self.violation(f"fmi2Instantiate({kind}) returned NULL without logging an error")
        self.check_logs(None, logs, f"fmi2Instantiate({kind})")

    def instantiate(self):
        self.n_inst += 1
        name = f"fuzz-{self.n_inst}"
        res = self.resource_uri.encode()
        r = self.rng.random()
        if r < 0.1:
            res = self.rng.choice([None, b"", b"http://example.invalid/x", b"file:///no/such/dir/%zz"])
        self.logs = []
        self.record("fmi2Instantiate", None)
        c = self.f["fmi2Instantiate"](name.encode(), 1, self.guid, res, byref(self.callbacks),
                                      self.rng.choice([0, 1]), self.rng.choice([0, 1, 1]))
        logs, self.logs = self.logs, []
        if not c:
            self.violation(f"fmi2Instantiate({name}, resources={res!r}) returned NULL: {logs}")
            return None
        inst = Instance(c, name)
        self.check_logs(inst, logs, "fmi2Instantiate")
        return inst

    def free_instance(self, inst):
        for st, _ in list(inst.states):
            if inst.state != X:
                self.invoke(inst, "fmi2FreeFMUstate", [byref(st)], E_OK)
        inst.states.clear()
        self.logs = []
        self.record("fmi2FreeInstance", inst)
        self.f["fmi2FreeInstance"](inst.c)
        self.check_logs(inst, self.logs, "fmi2FreeInstance")
        inst.c = None

    # ---- the calls ---------------------------------------------------------------------
    def op_setup(self, inst):
        r = self.rng.random()
        tol_def, tol = self.rng.choice([(0, 0.0), (1, 1e-6), (1, 1e-3)])
        start, stop_def, stop = 0.0, 0, 0.0
        tags, expect = [], E_OK
        if r < 0.5:
            start = self.rng.choice([0.0, 0.0, 1.5, -10.0, 100.0])
        elif r < 0.6:
            start = self.rng.choice([math.nan, math.inf, -math.inf])
            tags, expect = ["non_finite"], E_ERROR
        elif r < 0.7:
            tol_def, tol = 1, self.rng.choice([0.0, -1.0, math.nan])
            tags, expect = ["bad_tolerance"], E_ERROR
        elif r < 0.85:
            stop_def, stop = 1, start + self.rng.choice([0.05, 0.2, 1.0, 10.0])
        elif r < 0.95:
            stop_def, stop = 1, start + self.rng.choice([-1.0, math.nan, math.inf])
            tags, expect = ["bad_stop_time"], E_ERROR
        else:
            start = self.rng.choice([1e15, -1e15])
            tags = ["huge_time"]
            expect = E_ANY

        def after(status):
            if status <= WARNING:
                inst.t, inst.stop, inst.setup_done = start, (stop if stop_def else None), True
                if expect == E_ANY:
                    inst.tainted = True

        self.invoke(inst, "fmi2SetupExperiment", [tol_def, tol, start, stop_def, stop], expect, tags, after=after)

    def op_enter(self, inst):
        expect = E_OK if (inst.setup_done and not inst.tainted) else E_ANY

        def after(status):
            if status <= WARNING:
                inst.state = N

        self.invoke(inst, "fmi2EnterInitializationMode", [], expect, after=after)

    def op_exit(self, inst):
        expect = E_OK if not inst.tainted else E_ANY

        def after(status):
            if status <= WARNING:
                inst.state = C

        self.invoke(inst, "fmi2ExitInitializationMode", [], expect, after=after)

    def op_step(self, inst):
        r = self.rng.random()
        cur, h, tags, expect = inst.t, self.rng.choice([0.001, 0.01, 0.01, 0.02, MAX_STEP, 0.0123]), [], E_OK
        if r < 0.06:
            h = self.rng.choice([math.nan, math.inf, -math.inf, -0.01, -1e300])
            tags, expect = ["bad_step_size"], E_ERROR
        elif r < 0.12:
            off = self.rng.choice([1.0, -0.5, 1e-3, math.nan])
            cur = inst.t + off
            tags, expect = ["bad_time"], E_ERROR
            if abs(off) <= 1e-6 * MAX_STEP + 8 * math.ulp(inst.t):  # within the documented tolerance
                expect = E_ANY
        elif r < 0.14:
            h, expect, tags = 0.0, E_ANY, ["zero_step"]
        if expect == E_OK and inst.stop is not None:
            # The FMU's tolerance is 1e-6 of a step plus 8 ulp: between the two bounds either outcome.
            over = inst.t + h - inst.stop
            if over > 1e-6 * MAX_STEP + 8 * math.ulp(inst.stop):
                tags, expect = ["past_stop_time"], E_ERROR
            elif over > 8 * math.ulp(inst.stop):
                expect = E_ANY
        if expect == E_OK and inst.tainted:
            expect = E_ANY

        def after(status):
            if status <= WARNING:
                inst.t += h
            elif status == DISCARD:
                inst.state = F

        self.invoke(inst, "fmi2DoStep", [cur, h, self.rng.choice([0, 1])], expect, tags, after=after)

    def op_terminate(self, inst):
        def after(status):
            if status <= WARNING:
                inst.state = T

        self.invoke(inst, "fmi2Terminate", [], E_OK if not inst.tainted else E_ANY, after=after)

    def op_reset(self, inst):
        def after(status):
            if status <= WARNING:
                inst.state, inst.t, inst.stop, inst.tainted, inst.setup_done = I, 0.0, None, False, False

        self.invoke(inst, "fmi2Reset", [], E_OK, after=after)

    def op_debug_logging(self, inst):
        r = self.rng.random()
        on = self.rng.choice([0, 1])
        if r < 0.3:
            self.invoke(inst, "fmi2SetDebugLogging", [on, 0, None], E_OK)
        elif r < 0.6 and self.categories:
            cats = self.rng.sample(self.categories, self.rng.randint(1, len(self.categories)))
            arr = (c_char_p * (len(cats) + 1))(*[c.encode() for c in cats], b"padding")
            self.invoke(inst, "fmi2SetDebugLogging", [on, len(cats), arr], E_OK)
        elif r < 0.75:
            arr = (c_char_p * 2)(b"noSuchCategory", b"logAll")
            self.invoke(inst, "fmi2SetDebugLogging", [on, 2, arr], E_ERROR, ["unknown_category"])
        elif r < 0.9:
            self.invoke(inst, "fmi2SetDebugLogging", [on, 2, None], E_ERROR, ["null_pointer"])
        else:
            arr = (c_char_p * 2)(b"logAll", None)
            self.invoke(inst, "fmi2SetDebugLogging", [on, 2, arr], E_ERROR, ["null_pointer"])

    def op_get(self, inst, kind):
        fn = {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean",
              "String": "fmi2GetString"}[kind]
        pool = {"Real": self.reals, "Integer": self.ints, "Boolean": self.bools, "String": self.strings}[kind]
        ctype = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": c_char_p}[kind]
        vrs, tags = self.pick_vrs(pool, kind)
        vr_arr, val_arr, n, pad = self.arrays(vrs, ctype)
        canary = {"Real": -1.2345e-300, "Integer": -987654, "Boolean": 42, "String": None}[kind]
        for k in range(n + pad):
            val_arr[k] = canary
        if pad:
            self.misuse["short_n"] += 1
        expect = E_ERROR if tags else (E_ANY if inst.tainted else E_OK)
        r = self.rng.random()
        a_vr, a_val = vr_arr, val_arr
        if n and r < 0.06:
            a_vr, tags, expect = None, tags | {"null_pointer"}, E_ERROR
        elif n and r < 0.12:
            a_val, tags, expect = None, tags | {"null_pointer"}, E_ERROR
        elif not n and r < 0.2:
            a_vr, a_val = None, None  # n = 0: NULL arrays are fine
        status = self.invoke(inst, fn, [a_vr, n, a_val], expect, sorted(tags))
        if status is None:
            return
        for k in range(n, n + pad):
            if val_arr[k] != canary:
                self.violation(f"{fn} with n = {n} wrote element {k} of the buffer")
        if status in (OK, WARNING) and a_val is not None:
            for k in range(n):
                x = val_arr[k]
                if kind == "Real" and not math.isfinite(x) and not inst.tainted:
                    self.violation(f"{fn} returned {x} for vr {vrs[k]} in state {inst.state}")
                if kind == "Boolean" and x not in (0, 1):
                    self.violation(f"{fn} returned {x} (not fmi2True/fmi2False) for vr {vrs[k]}")
                if kind == "Integer":
                    v = self.var_of("Integer", vrs[k])
                    if v is not None and v.type == "Enumeration" and self.enum_items.get(v.name):
                        if not 1 <= x <= self.enum_items[v.name]:
                            self.violation(f"{fn}: Enumeration {v.name} = {x} is not an item")

    def op_set_real(self, inst):
        pool = [v for v in self.reals if v.causality in ("input", "parameter")] or self.reals
        if self.rng.random() < 0.15:
            pool = self.reals  # outputs and locals too
        vrs, tags = self.pick_vrs(pool, "Real")
        vals, expect, taint = [], E_OK, False
        exps = []
        for vr in vrs:
            v = self.var_of("Real", vr)
            x = self.rnd_real(v) if v is not None else self.rng.uniform(-10, 10)
            vals.append(x)
            if v is None:
                exps.append(E_ERROR)
                continue
            e, t, tt = self.real_expectation(v, x, inst)
            exps.append(e)
            tags.update(t)
            taint |= tt and e != E_ERROR
        if any(e == E_ERROR for e in exps) or ("unknown_vr" in tags or "wrong_type" in tags):
            expect = E_ERROR
        elif all(e == E_OK for e in exps):
            expect = E_OK
        else:
            expect = E_ANY
        self._set(inst, "fmi2SetReal", c_double, vrs, vals, expect, tags, taint)

    def op_set_int(self, inst):
        vrs, tags = self.pick_vrs(self.ints, "Integer")
        vals, exps, taint = [], [], False
        for vr in vrs:
            v = self.var_of("Integer", vr)
            if v is None:
                vals.append(self.rng.randint(-5, 5))
                exps.append(E_ERROR)
                continue
            settable, why = self.settable(v, inst.state)
            lo = int(v.min) if v.min is not None else None
            hi = int(v.max) if v.max is not None else None
            if v.type == "Enumeration" and self.enum_items.get(v.name):
                lo, hi = 1, self.enum_items[v.name]
            x = self.rng.choice([0, -1, 1, 2, 3, 2 ** 31 - 1, -2 ** 31] + ([lo, hi, lo - 1, hi + 1] if lo is not None
                                                                               and hi is not None else []))
            x = max(-2 ** 31, min(2 ** 31 - 1, x))
            vals.append(x)
            if not settable:
                exps.append(E_ERROR)
                tags.add(why)
            elif (lo is not None and x < lo) or (hi is not None and x > hi):
                exps.append(E_ERROR)
                tags.add("out_of_range")
            else:
                exps.append(E_ANY if v.causality != "input" else E_OK)
                taint |= v.causality != "input"
        expect = E_ERROR if (any(e == E_ERROR for e in exps) or tags & {"unknown_vr", "wrong_type"}) else (
            E_OK if all(e == E_OK for e in exps) else E_ANY)
        self._set(inst, "fmi2SetInteger", c_int, vrs, vals, expect, tags, taint)

    def op_set_bool(self, inst):
        vrs, tags = self.pick_vrs(self.bools, "Boolean")
        vals, exps, taint = [], [], False
        for vr in vrs:
            v = self.var_of("Boolean", vr)
            vals.append(self.rng.choice([0, 1, 1, 0, 2, -1]))
            if v is None:
                exps.append(E_ERROR)
                continue
            settable, why = self.settable(v, inst.state)
            if not settable:
                exps.append(E_ERROR)
                tags.add(why)
            else:
                exps.append(E_ANY)
                taint = True
        expect = E_ERROR if (any(e == E_ERROR for e in exps) or tags & {"unknown_vr", "wrong_type"}) else (
            E_OK if all(e == E_OK for e in exps) else E_ANY)
        self._set(inst, "fmi2SetBoolean", c_int, vrs, vals, expect, tags, taint)

    def op_set_string(self, inst):
        vrs, tags = self.pick_vrs(self.strings, "String")
        vals = [self.rng.choice([b"", b"abc", "\u00e9".encode(), b"%s%n%s"]) for _ in vrs]
        expect = E_ERROR if (tags or not self.strings) and vrs else E_ANY
        self._set(inst, "fmi2SetString", c_char_p, vrs, vals, expect, tags, bool(vrs))

    def _set(self, inst, fn, ctype, vrs, vals, expect, tags, taint):
        vr_arr, val_arr, n, pad = self.arrays(vrs, ctype, vals)
        if pad:
            self.misuse["short_n"] += 1
        r = self.rng.random()
        a_vr, a_val = vr_arr, val_arr
        if n and r < 0.05:
            a_vr, expect, tags = None, E_ERROR, set(tags) | {"null_pointer"}
        elif n and r < 0.10:
            a_val, expect, tags = None, E_ERROR, set(tags) | {"null_pointer"}
        elif not n and r < 0.3:
            a_vr, a_val = None, None

        def after(status):
            if status <= WARNING and taint:
                inst.tainted = True

        self.invoke(inst, fn, [a_vr, n, a_val], expect, sorted(tags), after=after)

    # FMU states
    def op_get_state(self, inst):
        r = self.rng.random()
        if r < 0.07:
            self.invoke(inst, "fmi2GetFMUstate", [None], E_ERROR, ["null_pointer"])
            return
        if inst.states and r < 0.35:
            i = self.rng.randrange(len(inst.states))
            st = inst.states[i][0]

            def after(status):
                if status <= WARNING:
                    inst.states[i] = (st, Snapshot(inst))

            self.invoke(inst, "fmi2GetFMUstate", [byref(st)], E_OK, ["overwrite_state"], after=after)
            return
        st = c_void_p(None)

        def after(status):
            if status <= WARNING:
                if not st.value:
                    self.violation("fmi2GetFMUstate returned OK and a NULL state")
                else:
                    inst.states.append((st, Snapshot(inst)))

        self.invoke(inst, "fmi2GetFMUstate", [byref(st)], E_OK, after=after)

    def op_set_state(self, inst):
        if not inst.states or self.rng.random() < 0.1:
            self.invoke(inst, "fmi2SetFMUstate", [None], E_ERROR, ["null_pointer"])
            return
        st, snap = self.rng.choice(inst.states)

        def after(status):
            if status <= WARNING:
                self.restore(inst, snap)

        self.invoke(inst, "fmi2SetFMUstate", [st], E_OK, after=after)

    def restore(self, inst, snap):
        inst.state, inst.t, inst.tainted = snap.state, snap.t, snap.tainted
        inst.setup_done, inst.stop = snap.setup_done, snap.stop

    def op_free_state(self, inst):
        r = self.rng.random()
        if r < 0.1:
            self.invoke(inst, "fmi2FreeFMUstate", [None], E_ERROR, ["null_pointer"])
            return
        if not inst.states or r < 0.25:
            st = c_void_p(None)
            self.invoke(inst, "fmi2FreeFMUstate", [byref(st)], E_OK, ["free_null_state"])
            return
        i = self.rng.randrange(len(inst.states))
        st = inst.states[i][0]

        def after(status):
            if status <= WARNING:
                inst.states.pop(i)
                if st.value:
                    self.violation("fmi2FreeFMUstate did not set the state to NULL")

        self.invoke(inst, "fmi2FreeFMUstate", [byref(st)], E_OK, after=after)

    def op_serialize(self, inst):
        if not inst.states:
            size = c_size_t(0)
            self.invoke(inst, "fmi2SerializedFMUstateSize", [None, byref(size)], E_ERROR, ["null_pointer"])
            return
        st, snap = self.rng.choice(inst.states)
        size = c_size_t(0)
        if self.rng.random() < 0.08:
            self.invoke(inst, "fmi2SerializedFMUstateSize", [st, None], E_ERROR, ["null_pointer"])
            return
        s = self.invoke(inst, "fmi2SerializedFMUstateSize", [st, byref(size)], E_OK)
        if s is None or s > WARNING:
            return
        n = size.value
        if n == 0 or n > 1 << 28:
            self.violation(f"fmi2SerializedFMUstateSize gave {n} bytes")
            return
        r = self.rng.random()
        buf = ctypes.create_string_buffer(n + 16)
        if r < 0.12:
            k = self.rng.choice([0, 1, n // 2, n - 1])
            self.invoke(inst, "fmi2SerializeFMUstate", [st, buf, k], E_ERROR, ["short_buffer"])
            return
        if r < 0.18:
            self.invoke(inst, "fmi2SerializeFMUstate", [st, None, n], E_ERROR, ["null_pointer"])
            return
        extra = self.rng.choice([0, 0, 16])
        s = self.invoke(inst, "fmi2SerializeFMUstate", [st, buf, n + extra], E_OK)
        if s is not None and s <= WARNING:
            blob = buf.raw[:n]
            if len(self.blobs) < 64:
                self.blobs.append((blob, snap))
            else:
                self.blobs[self.rng.randrange(64)] = (blob, snap)

    def corrupt(self, blob):
        r = self.rng.random()
        if r < 0.25:
            return blob[: self.rng.randrange(len(blob))], "truncated_state"
        if r < 0.55:
            b = bytearray(blob)
            for _ in range(self.rng.choice([1, 1, 2, 8])):
                b[self.rng.randrange(len(b))] = self.rng.randrange(256)
            return bytes(b), "corrupted_state"
        if r < 0.7:
            # a plausible edit of a number in a text format: digits changed
            b = bytearray(blob)
            digits = [i for i, ch in enumerate(b) if 48 <= ch <= 57]
            for i in self.rng.sample(digits, min(len(digits), 3)):
                b[i] = self.rng.randrange(48, 58)
            return bytes(b), "edited_state"
        if r < 0.85:
            return bytes(self.rng.randrange(256) for _ in range(self.rng.choice([1, 7, 64, 1000]))), "garbage_state"
        return blob + blob[: self.rng.randrange(1, 50)], "extended_state"

    def op_deserialize(self, inst):
        r = self.rng.random()
        into_existing = inst.states and self.rng.random() < 0.3
        idx = self.rng.randrange(len(inst.states)) if into_existing else None
        st = inst.states[idx][0] if into_existing else c_void_p(None)
        if r < 0.06:
            self.invoke(inst, "fmi2DeSerializeFMUstate", [None, 10, byref(st)], E_ERROR, ["null_pointer"])
            return
        if r < 0.1 and self.blobs:
            blob = self.blobs[0][0]
            self.invoke(inst, "fmi2DeSerializeFMUstate", [blob, len(blob), None], E_ERROR, ["null_pointer"])
            return
        if r < 0.13:
            self.invoke(inst, "fmi2DeSerializeFMUstate", [None, 0, byref(st)], E_ERROR, ["empty_state"])
            return
        if not self.blobs:
            data, tag, snap, expect = b"{}", "garbage_state", None, E_ERROR
        elif r < 0.5:
            data, snap = self.rng.choice(self.blobs)
            tag, expect = None, E_OK
        else:
            base, snap = self.rng.choice(self.blobs)
            data, tag = self.corrupt(base)
            expect = E_ERROR if tag in ("truncated_state", "garbage_state", "extended_state") else E_ANY
            if tag == "truncated_state" and len(data) == 0:
                tag = "empty_state"
        buf = ctypes.create_string_buffer(data, len(data)) if data else None
        tags = [tag] if tag else []

        def after(status):
            if status <= WARNING:
                s = snap if snap is not None and tag is None else None
                if s is None:  # a corrupted state that parsed: anything may follow from it
                    s = Snapshot(inst)
                    s.state, s.tainted = (snap.state if snap else inst.state), True
                if into_existing:
                    inst.states[idx] = (st, s)
                else:
                    if not st.value:
                        self.violation("fmi2DeSerializeFMUstate returned OK and a NULL state")
                    else:
                        inst.states.append((st, s))

        self.invoke(inst, "fmi2DeSerializeFMUstate", [buf, len(data), byref(st)], expect, tags, after=after)

    def op_status(self, inst):
        r = self.rng.random()
        kind = self.rng.choice([0, 1, 2, 3, 7, -1])
        if r < 0.1:
            fn = self.rng.choice(["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                                  "fmi2GetBooleanStatus", "fmi2GetStringStatus"])
            self.invoke(inst, fn, [kind, None], E_ERROR, ["null_pointer"])
            return
        if r < 0.4:
            v = c_double(math.nan)
            s = self.invoke(inst, "fmi2GetRealStatus", [2, byref(v)], E_OK)
            if s is not None and s <= WARNING and not inst.tainted and inst.state not in (T, E):
                if not abs(v.value - inst.t) <= 1e-9 * max(1.0, abs(inst.t)):
                    self.violation(f"fmi2LastSuccessfulTime is {v.value}, the oracle's time is {inst.t}")
            return
        if r < 0.6:
            v = c_int(7)
            s = self.invoke(inst, "fmi2GetBooleanStatus", [3, byref(v)], E_OK)
            if s is not None and s <= WARNING and v.value not in (0, 1):
                self.violation(f"fmi2GetBooleanStatus(fmi2Terminated) gave {v.value}")
            return
        fn = self.rng.choice(["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetStringStatus",
                              "fmi2GetBooleanStatus"])
        out = {"fmi2GetStatus": c_int, "fmi2GetRealStatus": c_double, "fmi2GetIntegerStatus": c_int,
               "fmi2GetStringStatus": c_char_p, "fmi2GetBooleanStatus": c_int}[fn]()
        self.invoke(inst, fn, [kind, byref(out)], E_ANY, ["status_query"])

    def op_unsupported(self, inst):
        """Functions this kind of FMU does not provide: model exchange, derivatives, cancel."""
        r = self.rng.random()
        buf = (c_double * 16)()
        ibuf = (c_int * 16)()
        vr = (c_uint * 2)(*(self.all_vrs[:2] if len(self.all_vrs) >= 2 else [0, 0]))
        tags = ["unsupported_function"]
        if r < 0.15:
            self.invoke(inst, "fmi2CancelStep", [], E_ERROR, tags)
        elif r < 0.3 and not self.md.coSimulation.providesDirectionalDerivative:
            self.invoke(inst, "fmi2GetDirectionalDerivative", [vr, 1, vr, 1, buf, buf], E_ERROR, tags)
        elif r < 0.4 and not self.md.coSimulation.canInterpolateInputs:
            self.invoke(inst, "fmi2SetRealInputDerivatives", [vr, 1, ibuf, buf], E_ERROR, tags)
        elif r < 0.5 and not self.md.coSimulation.maxOutputDerivativeOrder:
            self.invoke(inst, "fmi2GetRealOutputDerivatives", [vr, 1, ibuf, buf], E_ERROR, tags)
        elif self.md.modelExchange is None:
            fn = self.rng.choice(ME_FUNCTIONS)
            args = {"fmi2EnterEventMode": [], "fmi2NewDiscreteStates": [ctypes.cast(buf, c_void_p)],
                    "fmi2EnterContinuousTimeMode": [], "fmi2CompletedIntegratorStep": [1, ibuf, ibuf],
                    "fmi2SetTime": [0.5]}.get(fn, [buf, 2])
            self.invoke(inst, fn, args, E_ERROR, tags)

    def op_null_component(self, inst):
        r = self.rng.random()
        buf = (c_double * 2)()
        vr = (c_uint * 1)(self.all_vrs[0])
        if r < 0.3:
            self.invoke(inst, "fmi2DoStep", [0.0, 0.01, 1], E_ERROR, null_component=True)
        elif r < 0.6:
            self.invoke(inst, "fmi2GetReal", [vr, 1, buf], E_ERROR, null_component=True)
        elif r < 0.8:
            self.invoke(inst, "fmi2Reset", [], E_ERROR, null_component=True)
        else:
            st = c_void_p(None)
            self.invoke(inst, "fmi2GetFMUstate", [byref(st)], E_ERROR, null_component=True)
        if r < 0.1:
            self.record("fmi2FreeInstance", None)
            self.f["fmi2FreeInstance"](None)

    # ---- probe ---------------------------------------------------------------------------
    def probe(self, inst):
        """After fmi2Reset a normal run must work."""
        self.probes += 1
        before = len(self.violations)
        self.op_reset(inst)
        self.invoke(inst, "fmi2SetupExperiment", [0, 0.0, 0.0, 0, 0.0], E_OK,
                    after=lambda s: setattr(inst, "setup_done", True))
        self.invoke(inst, "fmi2EnterInitializationMode", [], E_OK, after=lambda s: setattr(inst, "state", N))
        self.invoke(inst, "fmi2ExitInitializationMode", [], E_OK, after=lambda s: setattr(inst, "state", C))
        for _ in range(3):
            self.invoke(inst, "fmi2DoStep", [inst.t, 0.01, 1], E_OK, after=lambda s: setattr(inst, "t", inst.t + 0.01))
        if self.real_outputs:
            vrs = [v.valueReference for v in self.real_outputs]
            arr, out = (c_uint * len(vrs))(*vrs), (c_double * len(vrs))()
            self.invoke(inst, "fmi2GetReal", [arr, len(vrs), out], E_OK)
            bad = [(v.name, out[k]) for k, v in enumerate(self.real_outputs) if not math.isfinite(out[k])]
            if bad:
                self.violation(f"outputs not finite after reset and a normal run: {bad[:5]}")
        self.invoke(inst, "fmi2Terminate", [], E_OK, after=lambda s: setattr(inst, "state", T))
        if len(self.violations) > before:
            self.violation("the instance was not usable again after fmi2Reset")

    # ---- driver --------------------------------------------------------------------------
    def pick_op(self, inst):
        legal = {
            I: [self.op_setup, self.op_setup, self.op_enter, self.op_set_real, self.op_set_real, self.op_set_bool],
            N: [self.op_exit, self.op_exit, self.op_set_real, lambda i: self.op_get(i, "Real")],
            C: [self.op_step] * 6 + [self.op_set_real, self.op_set_real, lambda i: self.op_get(i, "Real"),
                                     self.op_terminate, self.op_get_state, self.op_status],
            F: [self.op_terminate, self.op_reset, lambda i: self.op_get(i, "Real")],
            T: [self.op_reset, self.op_reset, lambda i: self.op_get(i, "Real"), self.op_set_state],
            E: [self.op_reset, self.op_reset, lambda i: self.op_get(i, "Real"), self.op_set_state],
        }[inst.state]
        anything = [self.op_setup, self.op_enter, self.op_exit, self.op_step, self.op_terminate, self.op_reset,
                    self.op_debug_logging, lambda i: self.op_get(i, "Real"), lambda i: self.op_get(i, "Integer"),
                    lambda i: self.op_get(i, "Boolean"), lambda i: self.op_get(i, "String"), self.op_set_real,
                    self.op_set_int, self.op_set_bool, self.op_set_string, self.op_get_state, self.op_get_state,
                    self.op_set_state, self.op_free_state, self.op_serialize, self.op_serialize, self.op_deserialize,
                    self.op_deserialize, self.op_status, self.op_unsupported, self.op_null_component]
        return self.rng.choice(legal if self.rng.random() < 0.55 else anything)

    def run(self, n_calls):
        while self.calls < n_calls:
            self.episodes += 1
            if self.rng.random() < 0.3:
                self.instantiate_bad()
            inst = self.instantiate()
            if inst is None:
                break
            for _ in range(self.rng.randint(10, 90)):
                if inst.state == X or self.calls >= n_calls:
                    break
                was = inst.state
                self.pick_op(inst)(inst)
                if inst.state in (T, E) and was not in (T, E) and self.rng.random() < 0.3:
                    self.probe(inst)
            if inst.state != X:
                self.probe(inst)
            self.free_instance(inst)
        return self.summary()

    def summary(self):
        return {
            "calls": self.calls,
            "episodes": self.episodes,
            "probes": self.probes,
            "distinct_bigrams": len(self.bigrams),
            "distinct_trigrams": len(self.trigrams),
            "distinct_call_state_pairs": len(self.call_state_pairs),
            "functions_called": len({a for a, _ in self.bigrams} | {b for _, b in self.bigrams}),
            "misuse_cases": sum(self.misuse.values()),
            "misuse": dict(sorted(self.misuse.items())),
            "statuses": dict(sorted(self.status_counts.items())),
            "max_call_seconds": [round(self.max_call_s[0], 4), self.max_call_s[1]],
            "violations": self.violations[:50],
            "n_violations": len(self.violations),
        }

    def close(self):
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("fmu")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--calls", type=int, default=3000)
    ap.add_argument("--json", help="write the summary here too")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--trace", action="store_true", help="print every call")
    ap.add_argument("--saturating-inputs", action="store_true",
                    help="the FMU documents that it accepts every finite input value (saturating it): "
                         "then any finite input must give fmi2OK/fmi2Warning")
    ap.add_argument("--self-test-crash", action="store_true", help="crash on purpose (tests the harness)")
    a = ap.parse_args(argv)
    fz = Fuzzer(a.fmu, a.seed, a.verbose, a.saturating_inputs)
    fz.trace = a.trace
    if a.self_test_crash:
        ctypes.string_at(0)  # SIGSEGV
    t0 = time.perf_counter()
    try:
        s = fz.run(a.calls)
    finally:
        fz.close()
    s["seconds"] = round(time.perf_counter() - t0, 2)
    s["seed"] = a.seed
    text = json.dumps(s, indent=1)
    print(text)
    if a.json:
        with open(a.json, "w") as fh:
            fh.write(text)
    return 0 if not s["n_violations"] else 1


if __name__ == "__main__":
    sys.exit(main())
