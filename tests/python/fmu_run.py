"""Drive a hang-off FMU with fmpy, for tests/tests/fmu_fmpy.rs.

    fmu_run.py validate FMU
        prints JSON {"problems": [...], "entries": [...]} (fmpy.validation.validate_fmu and
        the archive's file names)

    fmu_run.py harmonic FMU --amplitude A --omega W --step H --stop T --damping-model I
                        --master explicit|simulate_fmu --out JSON
        pitch = A sin(W t) with pitch_vel and pitch_acc tied to it, from t = 0 to T in steps
        of H, the state starting at static equilibrium; writes JSON {"time": [...],
        "<output>": [...]} at every communication point after the first.
        - explicit: fmpy's FMU2Slave driven step by step, every input set with its value at
          the communication point and, through fmi2SetRealInputDerivatives, the slope of the
          chord to the next point (the FMU is exact for such piecewise-linear inputs);
        - simulate_fmu: fmpy.simulate_fmu with validate=True and the sampled input table
          (values only: fmpy holds them over each step).

    fmu_run.py slack FMU --amplitude A --omega W --step H --stop T --out JSON
        fmpy.simulate_fmu (validate=True) with the Boolean parameter slack = True as a start
        value and heave = A sin(W t) (with heave_vel and heave_acc tied to it) sampled every
        H s (held over each step); writes JSON {"time": [...], "dtype": {name: numpy dtype},
        "<name>": [...]} for any_slack, slack_segments, load_cell_main and slack at every
        communication point (Booleans as JSON true/false).
"""

import argparse
import json
import math
import shutil
import sys
import zipfile

import numpy as np
import fmpy
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

PITCH = ["pitch", "pitch_vel", "pitch_acc"]


def pitch_values(a, w, t):
    return [a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t)]


def validate(path):
    with zipfile.ZipFile(path) as z:
        entries = sorted(z.namelist())
    print(json.dumps({"problems": validate_fmu(path), "entries": entries}))


def harmonic_explicit(args, md, outputs):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    # getReal reads the Real outputs (slack_segments is Integer, any_slack Boolean).
    real = {v.name for v in md.modelVariables if v.type == "Real"}
    outputs = [n for n in outputs if n in real]
    unzipdir = extract(args.fmu)
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="harmonic")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.setInteger([vr["damping_model"]], [args.damping_model])
        slave.enterInitializationMode()
        pv = [vr[n] for n in PITCH]
        slave.setReal(pv, pitch_values(args.amplitude, args.omega, 0.0))
        slave.exitInitializationMode()
        out_vrs = [vr[n] for n in outputs]
        h = args.step
        n = int(round(args.stop / h))
        result = {"time": []}
        for name in outputs:
            result[name] = []
        for k in range(n):
            t = k * h
            v0 = pitch_values(args.amplitude, args.omega, t)
            v1 = pitch_values(args.amplitude, args.omega, t + h)
            slave.setReal(pv, v0)
            slave.setRealInputDerivatives(pv, [1, 1, 1], [(b - a) / h for a, b in zip(v0, v1)])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            y = slave.getReal(out_vrs)
            result["time"].append(t + h)
            for name, value in zip(outputs, y):
                result[name].append(value)
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return result


def harmonic_simulate_fmu(args, md, outputs):
    h = args.step
    n = int(round(args.stop / h))
    t = np.arange(n + 1) * h
    others = [v.name for v in md.modelVariables if v.causality == "input" and v.name not in PITCH]
    dtype = [("time", np.double)] + [(name, np.double) for name in PITCH + others]
    rows = [(ti, *pitch_values(args.amplitude, args.omega, ti), *([0.0] * len(others))) for ti in t]
    signals = np.array(rows, dtype=dtype)
    res = fmpy.simulate_fmu(args.fmu, start_time=0.0, stop_time=args.stop, output_interval=h,
                            input=signals, output=outputs, validate=True,
                            start_values={"damping_model": args.damping_model})
    result = {"time": [float(x) for x in res["time"][1:]]}
    for name in outputs:
        result[name] = [float(x) for x in res[name][1:]]
    return result


def harmonic(args):
    md = read_model_description(args.fmu)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    if args.master == "explicit":
        result = harmonic_explicit(args, md, outputs)
    else:
        result = harmonic_simulate_fmu(args, md, outputs)
    with open(args.out, "w") as f:
        json.dump(result, f)


SLACK_RECORDED = ["any_slack", "slack_segments", "load_cell_main", "slack"]


def slack(args):
    h = args.step
    n = int(round(args.stop / h))
    t = np.arange(n + 1) * h
    a, w = args.amplitude, args.omega
    md = read_model_description(args.fmu)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    heave = {"heave": a * np.sin(w * t), "heave_vel": a * w * np.cos(w * t), "heave_acc": -a * w * w * np.sin(w * t)}
    signals = np.zeros(n + 1, dtype=[("time", np.double)] + [(name, np.double) for name in inputs])
    signals["time"] = t
    for name, values in heave.items():
        signals[name] = values
    res = fmpy.simulate_fmu(args.fmu, start_time=0.0, stop_time=args.stop, output_interval=h,
                            input=signals, output=SLACK_RECORDED, validate=True,
                            start_values={"slack": True})
    result = {"time": [float(x) for x in res["time"]], "dtype": {}}
    for name in SLACK_RECORDED:
        column = res[name]
        result["dtype"][name] = str(column.dtype)
        # .tolist() gives Python bool for a bool column, int for int32, float for float64.
        result[name] = column.tolist()
    with open(args.out, "w") as f:
        json.dump(result, f)


def main():
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("validate")
    v.add_argument("fmu")
    # Both runs: the FMU, a sine motion (amplitude, omega), communication step and stop
    # time [s], and the JSON file to write.
    runs = {}
    for command in ["harmonic", "slack"]:
        r = runs[command] = sub.add_parser(command)
        r.add_argument("fmu")
        r.add_argument("--amplitude", type=float, required=True)
        r.add_argument("--omega", type=float, required=True)
        r.add_argument("--step", type=float, required=True)
        r.add_argument("--stop", type=float, required=True)
        r.add_argument("--out", required=True)
    runs["harmonic"].add_argument("--damping-model", type=int, required=True)
    runs["harmonic"].add_argument("--master", choices=["explicit", "simulate_fmu"], default="explicit")
    args = p.parse_args()
    if args.command == "validate":
        validate(args.fmu)
    elif args.command == "slack":
        slack(args)
    else:
        harmonic(args)


if __name__ == "__main__":
    sys.exit(main())
