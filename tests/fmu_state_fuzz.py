"""Child process of tests/test_fmu_state_damage.py: damages serialized FMU states of the real FMU at
random and restores and steps each one through FMPy, so that a crash of the host is seen by the parent
as the exit status of this process.

    python -m tests.fmu_state_fuzz FMU_PATH CASES SEED

Prints one JSON line: {"cases": n, "refused": r, "ran": s, "kinds": {...}}.
"""

from __future__ import annotations

import json
import random
import struct
import sys
from pathlib import Path

from fmpy.fmi1 import FMICallException

from tests.fmu_harness import FmuRun

HOSTILE = (-1, -2, 0, 1, 2, 3, 5, 6, 7, 15, 16, 17, 95, 96, 97, 127, 128, 129, 4096, 100000, 2**31 - 1, -(2**31))
HEADER = 88  # bytes before the model in a serialized state (fmi2_shim.c, SER_HEADER_LEN)


def damage(good: bytes, small: list[int], rnd: random.Random, kind: str) -> bytes:
    """One damaged copy of the serialized state."""
    data = bytearray(good)
    model = len(good) - HEADER
    if kind == "bytes":
        for _ in range(rnd.randint(1, 8)):
            data[HEADER + rnd.randrange(model)] ^= rnd.randint(1, 255)
    elif kind == "integer":
        struct.pack_into("<i", data, HEADER + 4 * rnd.randrange(model // 4), rnd.choice(HOSTILE))
    elif kind == "index":  # where the state holds a small integer: an index, a count or a switch
        struct.pack_into("<i", data, HEADER + rnd.choice(small), rnd.choice(HOSTILE))
    elif kind == "header":
        data[rnd.randrange(HEADER)] ^= rnd.randint(1, 255)
    else:  # the length
        cut = rnd.randint(-64, 64)
        return bytes(data[: len(data) + cut]) if cut < 0 else bytes(data) + bytes(cut)
    return bytes(data)


def main(fmu_path: str, cases: int, seed: int) -> None:
    rnd = random.Random(seed)
    counts = {"cases": 0, "refused": 0, "ran": 0, "kinds": {}}
    with FmuRun(fmu_path=Path(fmu_path)) as run:
        run.setup()
        for k in range(5):
            run.step(table_z=0.004 * k, handwheel_angle=0.02 * k)
        fmu = run.fmu
        state = fmu.getFMUstate()
        good = bytes(fmu.serializeFMUstate(state))
        small = [off for off in range(0, len(good) - HEADER - 3, 4)
                 if -1 <= struct.unpack_from("<i", good, HEADER + off)[0] <= 200]
        for i in range(cases):
            kind = ("bytes", "integer", "index", "header", "length")[i % 5]
            data = damage(good, small, rnd, kind)
            restored = None
            try:
                restored = fmu.deSerializeFMUstate(data)
                fmu.setFMUstate(restored)
            except FMICallException:
                counts["refused"] += 1
            else:
                counts["ran"] += 1
                for j in range(2):
                    try:
                        fmu.doStep(currentCommunicationPoint=run.time + 0.01 * j, communicationStepSize=0.01)
                    except FMICallException:
                        break
            if restored is not None:
                fmu.freeFMUstate(restored)
            counts["cases"] += 1
            counts["kinds"][kind] = counts["kinds"].get(kind, 0) + 1
            fmu.setFMUstate(state)  # back to the undamaged state (also out of the error state)
        fmu.freeFMUstate(state)
    print(json.dumps(counts))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
