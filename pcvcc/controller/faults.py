"""The step's fault bits: what each means, which stop the robot, which latch.

The paper is silent on faults; a wheelchair with arms must not turn a bad reading into a lurch.
The bits are generated into the firmware header (PCVCC_FAULT_*) with their words, for messages.
"""

from __future__ import annotations

FAULT_INPUT = 1         # an input was NaN, infinite or beyond INPUT_LIMIT: stopped
FAULT_SINGULAR = 2      # KK' near singular: damped solve, still moving
FAULT_STALE = 4         # the measurement did not advance for stale_periods periods: stopped
FAULT_PARAM = 8         # the parameters were refused when set (the runtime's, not the step's): stopped
FAULT_OVERFLOW = 16     # the step's arithmetic overflowed: stopped, the latches kept
FAULT_TRACKING = 32     # tracking lost: stopped, latched
FAULT_OSCILLATION = 64  # a limit cycle or chatter: stopped, latched
FAULT_INNOVATION = 128  # the readings disagree with the estimate beyond what the sensors explain: stopped, latched
FAULT_MISMATCH = 256    # the innovations follow the commands' changes: a servo lag the law was not told: stopped, latched

FAULT_BITS = {"input": FAULT_INPUT, "singular": FAULT_SINGULAR, "stale": FAULT_STALE, "param": FAULT_PARAM,
              "overflow": FAULT_OVERFLOW, "tracking": FAULT_TRACKING, "oscillation": FAULT_OSCILLATION,
              "innovation": FAULT_INNOVATION, "mismatch": FAULT_MISMATCH}
FAULT_WORDS = {"input": "non-finite input", "singular": "K near singular", "stale": "stale sensor",
               "param": "bad parameters", "overflow": "overflow", "tracking": "tracking lost",
               "oscillation": "oscillation", "innovation": "readings disagree with the estimate",
               "mismatch": "servo model mismatch"}
STOPPING_FAULTS = (FAULT_INPUT | FAULT_STALE | FAULT_PARAM | FAULT_OVERFLOW | FAULT_TRACKING
                   | FAULT_OSCILLATION | FAULT_INNOVATION | FAULT_MISMATCH)
# latched: a run that ends in one failed
MONITOR_FAULTS = FAULT_TRACKING | FAULT_OSCILLATION | FAULT_INNOVATION | FAULT_MISMATCH

# An input entry whose magnitude passes this is no reading (1e12 m or rad): a fault, and nothing of
# it enters the memory. With every input and parameter bounded, the step's arithmetic cannot
# overflow in double or float (FLT_MAX = 3.4e38), so the memory it writes stays finite.
INPUT_LIMIT = 1e12
