"""Make granwave's example strain-gauge record: a DEM run of a chain of marble A disks (Paper I).

    python examples/make_marble_gauge_record.py [OUT.csv]

Calibrates the chain's K_n and C_n to marble A's 1210 m/s and the report's nine-disk
drop (granwave.rock.marble.calibrate_chain, the targets from granwave.report.rock), runs the 75 us pulse down it, reads
four gauges 7 mm above the contacts of disks 1, 2, 4 and 7 through the Hertz gauge
model, adds white noise of 2 % of the largest peak strain (seed 0) and writes the
record in granwave's gauge CSV format, with K_n, C_n, the noise and the seed in its
metadata so tests/rock/test_rock_gauges.py can regenerate it.  The speed that went in
(the noise-free contact-force peaks) is printed, and the speed that comes out.
"""

import sys
from pathlib import Path

from granwave.report.rock import GRADES, NINE_DISK_DROP
from granwave.rock import brazil, gauges, marble

OUT = brazil.shipped(marble.EXAMPLE_RECORD)


def main(out: Path = OUT) -> None:
    kn, cn, _ = marble.calibrate_chain(GRADES["A"].target_speed, NINE_DISK_DROP)
    rec, speed_in = marble.example_record(kn, cn)
    gauges.write_csv(rec, out, comment="DEM run of a 13-disk marble A chain, made by "
                                       "examples/make_marble_gauge_record.py")
    an = gauges.analyse(gauges.read_csv(out))
    print(f"{out}: speed in {speed_in:.1f} m/s, out {an.speed:.1f} +- {an.speed_error:.1f} m/s")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT)
