"""MDF 4 logs: crankcheck's reading of every channel against asammdf's, the multi-rate alignment
against an independent numpy implementation of its rules, `verify` on MDF against CSV, bad
files, and files written by crankcheck read back by asammdf.

Files are written by asammdf (several rates, compression, conversions, invalidation bits,
duplicate names, source paths) or, for what asammdf does not write (unsorted records with
record ids, bit-packed and big-endian integers, broken files), built byte by byte here with
`struct`; asammdf reading them is the reference. Uses the release `crankcheck` (built here by
cargo, as test_demo.py does), or the binary named by `CRANKCHECK_BIN`.
"""

import csv
import os
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest
from asammdf import MDF, Signal
from asammdf.blocks.source_utils import Source

from conftest import ROOT, target_dir

EXAMPLE_LOG = ROOT / "examples" / "logs" / "thesis_3rd_gear.csv"
VEHICLE = ROOT / "examples" / "vehicle" / "vehicle.toml"
REL = 1e-12


@pytest.fixture(scope="session")
def crankcheck() -> Path:
    given = os.environ.get("CRANKCHECK_BIN")
    if given:
        return Path(given)
    build = subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--bin", "crankcheck"], cwd=ROOT, capture_output=True, text=True
    )
    assert build.returncode == 0, build.stderr
    exe = target_dir() / "release" / "crankcheck"
    assert exe.is_file()
    return exe


def example_columns() -> tuple[list[str], np.ndarray]:
    with EXAMPLE_LOG.open() as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def vehicle_text() -> str:
    """The demo vehicle's toml with its table paths made absolute (for a copy elsewhere)."""
    text = VEHICLE.read_text()
    for table in ("gearbox_loss", "oil_pump_loss", "converter", "residual_loss"):
        text = text.replace(f'"{table}.csv"', f'"{VEHICLE.parent / table}.csv"')
    return text


def dump(crankcheck: Path, path: Path, *channels: str) -> list[dict]:
    """crankcheck's reading: one dict per channel (name, group, unit, time, value, invalid)."""
    args = [crankcheck, "mdf", "dump", path]
    for c in channels:
        args += ["--channel", c]
    run = subprocess.run(args, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out, current = [], None
    for line in run.stdout.splitlines():
        if line.startswith("# channel\t"):
            _, name, group, unit, n = line.split("\t")
            current = {"name": name, "group": int(group), "unit": unit, "rows": []}
            out.append(current)
        else:
            t, v, bad = line.split("\t")
            current["rows"].append((float(t), float(v), bad == "1"))
    for c in out:
        rows = np.array(c.pop("rows"), dtype=float).reshape(-1, 3)
        c["time"], c["value"], c["invalid"] = rows[:, 0], rows[:, 1], rows[:, 2].astype(bool)
    return out


def assert_close(ours: np.ndarray, theirs: np.ndarray, what: str):
    theirs = np.asarray(theirs, dtype=float)
    assert ours.shape == theirs.shape, f"{what}: {ours.shape} vs {theirs.shape}"
    both_nan = np.isnan(ours) & np.isnan(theirs)
    ok = both_nan | (np.abs(ours - theirs) <= REL * np.maximum(np.abs(theirs), 1e-300))
    assert ok.all(), f"{what}: first difference at {np.argmin(ok)}: {ours[~ok][:3]} vs {theirs[~ok][:3]}"


def compare_every_channel(crankcheck: Path, path: Path, text_channels: dict | None = None):
    """Every numeric channel crankcheck reads equals asammdf's (values, time, invalidation)."""
    ours = dump(crankcheck, path)
    assert ours, "no channel read"
    text_channels = {} if text_channels is None else text_channels
    with MDF(path) as mdf:
        for c in ours:
            # All samples, with the invalidation bits beside them (False would drop the invalid).
            sig = mdf.get(c["name"], group=c["group"], ignore_invalidation_bits=True)
            what = f"{path.name}: {c['name']} (group {c['group']})"
            assert_close(c["time"], sig.timestamps, what + " time")
            samples = sig.samples
            if samples.dtype.kind in "SUO":
                samples = np.array([text_number(s) for s in samples])
                text_channels.setdefault(c["name"], True)
            samples = samples.astype(float)
            invalid = (
                np.asarray(sig.invalidation_bits, dtype=bool)
                if sig.invalidation_bits is not None
                else np.zeros(len(samples), dtype=bool)
            )
            samples = np.where(invalid, np.nan, samples)
            assert_close(c["value"], samples, what)
            assert (c["invalid"] == (invalid | np.isnan(samples))).all(), what + " invalidation"
            if c["unit"]:
                assert c["unit"] == sig.unit, what
    return ours


def text_number(text) -> float:
    """The documented text rule, written again here: a number, or a two-state word."""
    if isinstance(text, bytes):
        text = text.decode()
    t = str(text).strip()
    if not t:
        return np.nan
    try:
        return float(t)
    except ValueError:
        pass
    words = {"closed": 1, "locked": 1, "on": 1, "true": 1, "active": 1, "engaged": 1}
    words |= {"open": 0, "unlocked": 0, "off": 0, "false": 0, "inactive": 0, "disengaged": 0}
    return float(words[t.lower()])


# --- files written by asammdf -------------------------------------------------------------------


@pytest.mark.parametrize("compression", [0, 1, 2])
def test_example_log_reads_as_asammdf_reads_it(crankcheck, tmp_path, compression):
    head, data = example_columns()
    path = tmp_path / f"example_{compression}.mf4"
    with MDF(version="4.10") as mdf:
        mdf.append([Signal(data[:, k], data[:, 0], name=head[k]) for k in range(1, len(head))])
        mdf.save(path, compression=compression)
    ours = compare_every_channel(crankcheck, path)
    assert {c["name"] for c in ours} >= set(head[1:])
    if compression:
        assert b"##DZ" in path.read_bytes()


def multirate_file(path: Path, seconds: float, compression: int = 2, fragment: int | None = None) -> None:
    """Wheel torques at 1 kHz (interpolated from the example log) in one group, the other
    signals at 10 ms in a second group, an oil temperature in both (a duplicate name), and an
    INCA-style `name\\source` channel with a source block. `fragment`: the data block size,
    so that the data are split into a list of blocks."""
    head, data = example_columns()
    t = data[:, 0]
    t = t[t <= seconds]
    n = len(t)
    fast_t = np.arange(int(round((t[-1] - t[0]) * 1000)) + 1) / 1000.0 + t[0]
    col = {h: data[:n, k] for k, h in enumerate(head)}
    with MDF(version="4.10") as mdf:
        if fragment:
            mdf.configure(write_fragment_size=fragment)
        fast = [
            Signal(np.interp(fast_t, t, col[h]), fast_t, name=h, unit="Nm")
            for h in ("sVcWts_Tq_WhlFL", "sVcWts_Tq_WhlFR")
        ]
        fast.append(Signal(np.full(len(fast_t), 80.0), fast_t, name="sVcTc_T_Atf", unit="degC"))
        mdf.append(fast, acq_name="ETK fast")
        units = {"sVcEc_n_Eng": "rpm", "sVcTc_n_Turb": "rpm", "sVcTc_n_GbxOut": "rpm", "sVcTc_T_Atf": "degC"}
        slow = [
            Signal(col[h], t, name=h, unit=units.get(h, ""))
            for h in head[1:]
            if h not in ("sVcWts_Tq_WhlFL", "sVcWts_Tq_WhlFR")
        ]
        slow.append(
            Signal(
                col["sVcEc_n_Eng"],
                t,
                name="nEng\\ETKC:1",
                unit="rpm",
                source=Source("ETKC:1", "ETKC:1", "ETKC:1", 1, 0),
            )
        )
        mdf.append(slow, acq_name="CAN 10 ms")
        mdf.save(path, compression=compression)


@pytest.mark.parametrize("compression", [0, 2])
def test_several_rates_duplicates_and_data_lists(crankcheck, tmp_path, compression):
    path = tmp_path / "multirate.mf4"
    # Blocks of 10,000 bytes: records are cut by block ends; DT blocks in a DL list, or
    # transposed DZ blocks behind an HL block.
    multirate_file(path, 60.0, compression, fragment=10_000)
    raw = path.read_bytes()
    assert b"##DL" in raw
    assert (b"##HL" in raw and b"##DZ" in raw) if compression else (b"##DT" in raw)
    ours = compare_every_channel(crankcheck, path)
    groups = {c["group"] for c in ours if c["name"] == "sVcTc_T_Atf"}
    assert groups == {0, 1}


def test_conversions_and_text_tables(crankcheck, tmp_path):
    n = 400
    t = np.arange(n) * 0.01
    raw = (np.arange(n) % 20).astype(np.int32)
    # Range tables on float raw values that never hit a range's upper end: asammdf 8.8 reads
    # integer raw values against ranges otherwise than `lower ≤ x ≤ upper`, and an upper end of
    # a range-to-text table as inside the range; the reader's end rules (float `x < upper`,
    # integer `x ≤ upper`) are unit-tested in crates/mdf4/src/conversion.rs.
    ranged = ("range_value", "range_text")
    conversions = {
        "linear": {"a": 0.5, "b": -40.0},
        "rational": {"P1": 0.0, "P2": 2.0, "P3": 1.0, "P4": 0.0, "P5": 0.0, "P6": 4.0},
        "algebraic": {"formula": "X * 2 + sqrt(X) - 1"},
        "table_interp": {"raw_0": 0, "phys_0": 0.0, "raw_1": 10, "phys_1": 100.0, "raw_2": 19, "phys_2": 50.0,
                         "interpolation": True},
        "table_nearest": {"raw_0": 0, "phys_0": 0.0, "raw_1": 10, "phys_1": 100.0, "raw_2": 19, "phys_2": 50.0},
        "range_value": {"lower_0": 0, "upper_0": 4.75, "phys_0": 1.0, "lower_1": 5, "upper_1": 9.75, "phys_1": 2.0,
                        "default": -1.0},
        "gear_text": {f"val_{k}": k for k in range(9)}
        | {f"text_{k}": str(k) for k in range(9)}
        | {"default_addr": "-1"},
        "lockup_text": {"val_0": 0, "text_0": "open", "val_1": 1, "text_1": "closed", "default_addr": "open"},
        "range_text": {"lower_0": 0, "upper_0": 9.75, "text_0": "off", "lower_1": 10, "upper_1": 19.75, "text_1": "on",
                       "default_addr": "off"},
    }
    path = tmp_path / "conversions.mf4"
    with MDF(version="4.10") as mdf:
        sigs = []
        for name, conv in conversions.items():
            values = raw % 2 if name == "lockup_text" else raw % 9 if name == "gear_text" else raw
            if name in ranged:
                values = raw.astype(np.float64) + 0.5 * (raw % 3 == 0)
            sigs.append(Signal(values, t, name=name, conversion=dict(conv)))
        mdf.append(sigs)
        mdf.save(path, compression=1)
    texts = {}
    ours = compare_every_channel(crankcheck, path, texts)
    assert {"gear_text", "lockup_text", "range_text"} <= set(texts)
    assert {c["name"] for c in ours} >= set(conversions)
    lockup = next(c for c in ours if c["name"] == "lockup_text")
    assert set(lockup["value"]) == {0.0, 1.0}


def test_invalidation_bits_make_invalid_samples(crankcheck, tmp_path):
    n = 500
    t = np.arange(n) * 0.01
    invalid = (np.arange(n) % 7) == 3
    path = tmp_path / "invalid.mf4"
    with MDF(version="4.10") as mdf:
        mdf.append([
            Signal(np.sin(t), t, name="withBits", invalidation_bits=invalid),
            Signal(np.cos(t), t, name="plain"),
        ])
        mdf.save(path)
    ours = compare_every_channel(crankcheck, path)
    c = next(c for c in ours if c["name"] == "withBits")
    assert (c["invalid"] == invalid).all()
    assert np.isnan(c["value"][invalid]).all() and np.isfinite(c["value"][~invalid]).all()


def test_big_endian_numpy_types(crankcheck, tmp_path):
    n = 300
    t = np.arange(n) * 0.01
    path = tmp_path / "be.mf4"
    k = np.arange(n)
    with MDF(version="4.10") as mdf:
        mdf.append([
            Signal((k * 3 - 400).astype(">i2"), t, name="i16be"),
            Signal((k * 70000).astype(">u4"), t, name="u32be"),
            Signal(np.sin(t).astype(">f4"), t, name="f32be"),
            Signal(np.cos(t).astype(">f8"), t, name="f64be"),
            Signal((k - 150).astype("<i8"), t, name="i64le"),
        ])
        mdf.save(path)
    compare_every_channel(crankcheck, path)


# --- files built byte by byte -------------------------------------------------------------------


class Builder:
    """A minimal MDF 4.10 writer: blocks are appended in order, links name blocks by index."""

    def __init__(self):
        self.blocks = []  # (id, links (int offsets or ("ref", index)), data)

    def add(self, bid: bytes, links, data: bytes) -> int:
        self.blocks.append([bid, list(links), data])
        return len(self.blocks) - 1

    def text(self, s: str) -> int:
        raw = s.encode() + b"\0"
        raw += b"\0" * (-len(raw) % 8)
        return self.add(b"##TX", [], raw)

    def build(self, version: bytes = b"4.10    ", number: int = 410) -> bytes:
        offsets, at = [], 64
        for bid, links, data in self.blocks:
            offsets.append(at)
            at += 24 + 8 * len(links) + len(data)
            at += -at % 8
        out = bytearray()
        out += b"MDF     " + version + b"handmade" + b"\0" * 4 + struct.pack("<H", number) + b"\0" * 34
        for (bid, links, data), off in zip(self.blocks, offsets):
            assert len(out) == off
            resolved = [offsets[x[1]] if isinstance(x, tuple) else x for x in links]
            length = 24 + 8 * len(links) + len(data)
            out += bid + b"\0" * 4 + struct.pack("<QQ", length, len(links))
            out += struct.pack(f"<{len(links)}Q", *resolved) + data
            out += b"\0" * (-len(out) % 8)
        return bytes(out)


def ref(i: int):
    return ("ref", i)


def cn_data(cn_type, sync, data_type, bit_offset, byte_offset, bit_count, flags=0, inval=0) -> bytes:
    return struct.pack("<BBBBIIIIBBH6d", cn_type, sync, data_type, bit_offset, byte_offset, bit_count, flags,
                       inval, 0, 0, 0, 0, 0, 0, 0, 0, 0)


def cg_data(record_id, cycles, data_bytes, inval_bytes=0) -> bytes:
    return struct.pack("<QQHHIII", record_id, cycles, 0, 0, 0, data_bytes, inval_bytes)


def unsorted_packed_file(n1: int = 200, n2: int = 77, self_cycle: bool = False, bad_offset: bool = False) -> bytes:
    """One data group, two channel groups with record ids 1 and 2, records interleaved:
    group 1 (16 data bytes): time f64, bit-packed little-endian unsigned and signed fields and
    big-endian signed and packed unsigned fields; group 2 (20 bytes): time f64, an f32 big
    endian and a u64 little endian."""
    b = Builder()
    hd = b.add(b"##HD", [0] * 6, b"\0" * 32)
    dg = b.add(b"##DG", [0, 0, 0, 0], struct.pack("<B7x", 1))
    layout1 = [
        ("time1", 2, 1, 4, 0, 0, 64),
        ("packedU", 0, 0, 0, 3, 8, 11),  # bits 3..13 of bytes 8-9, LE unsigned
        ("packedS", 0, 0, 2, 6, 9, 7),  # bits 6..12 of bytes 9-10, LE signed
        ("beS16", 0, 0, 3, 0, 11, 16),
        ("beU12", 0, 0, 1, 2, 13, 12),
    ]
    layout2 = [
        ("time2", 2, 1, 4, 0, 0, 64),
        ("f32be", 0, 0, 5, 0, 8, 32),
        ("u64le", 0, 0, 0, 0, 12, 64),
    ]
    if bad_offset:
        layout2[2] = ("u64le", 0, 0, 0, 0, 16, 64)
    cgs = []
    for rid, layout, n, size in ((1, layout1, n1, 16), (2, layout2, n2, 20)):
        cg = b.add(b"##CG", [0, 0, 0, 0, 0, 0], cg_data(rid, n, size))
        cns = []
        for name, cn_type, sync, dtype, bit_off, byte_off, bits in layout:
            tx = b.text(name)
            cns.append(b.add(b"##CN", [0, 0, ref(tx), 0, 0, 0, 0, 0],
                             cn_data(cn_type, sync, dtype, bit_off, byte_off, bits)))
        for a, c in zip(cns, cns[1:]):
            b.blocks[a][1][0] = ref(c)
        if self_cycle:
            b.blocks[cns[-1]][1][0] = ref(cns[-1])
        b.blocks[cg][1][1] = ref(cns[0])
        cgs.append(cg)
    b.blocks[cgs[0]][1][0] = ref(cgs[1])
    b.blocks[dg][1][1] = ref(cgs[0])
    rng = np.random.default_rng(7)
    records = bytearray()
    k1 = k2 = 0
    while k1 < n1 or k2 < n2:
        if k1 < n1 and (k2 >= n2 or rng.random() < 0.7):
            rec = bytearray(16)
            rec[0:8] = struct.pack("<d", k1 * 0.001)
            bits = int(rng.integers(0, 2**16))  # noise in the neighbouring bits
            rec[8:10] = struct.pack("<H", bits)
            u = int(rng.integers(0, 2**11))
            word = struct.unpack("<H", rec[8:10])[0] & ~(0x7FF << 3) | (u << 3)
            rec[8:10] = struct.pack("<H", word & 0xFFFF)
            s = int(rng.integers(-64, 64)) & 0x7F
            word = struct.unpack("<H", rec[9:11])[0] & ~(0x7F << 6) | (s << 6)
            rec[9:11] = struct.pack("<H", word & 0xFFFF)
            rec[11:13] = struct.pack(">h", int(rng.integers(-32768, 32768)))
            rec[13:15] = struct.pack(">H", int(rng.integers(0, 2**16)))
            records += b"\x01" + rec
            k1 += 1
        else:
            rec = struct.pack("<d", k2 * 0.0137) + struct.pack(">f", float(rng.normal())) + struct.pack(
                "<Q", int(rng.integers(0, 2**53)))
            records += b"\x02" + rec
            k2 += 1
    dt = b.add(b"##DT", [], bytes(records))
    b.blocks[dg][1][2] = ref(dt)
    b.blocks[hd][1][0] = ref(dg)
    return b.build()


def test_unsorted_bit_packed_and_big_endian_records(crankcheck, tmp_path):
    path = tmp_path / "unsorted.mf4"
    path.write_bytes(unsorted_packed_file())
    ours = compare_every_channel(crankcheck, path)
    names = {c["name"] for c in ours}
    assert {"packedU", "packedS", "beS16", "beU12", "f32be", "u64le"} <= names
    packed = next(c for c in ours if c["name"] == "packedS")
    assert packed["value"].min() < 0 <= packed["value"].max() < 64


# --- bad files ----------------------------------------------------------------------------------


def refused(crankcheck: Path, path: Path) -> str:
    run = subprocess.run([crankcheck, "mdf", "dump", path], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2, (run.returncode, run.stderr)
    assert "panicked" not in run.stderr
    assert str(path) in run.stderr
    return run.stderr


def test_bad_files_get_clear_errors(crankcheck, tmp_path):
    text = tmp_path / "not.mf4"
    text.write_text("time,a\n0,1\n")
    assert "not an MDF file" in refused(crankcheck, text)

    v3 = tmp_path / "v3.mdf"
    with MDF(version="3.30") as mdf:
        mdf.append([Signal(np.arange(10.0), np.arange(10.0) * 0.1, name="x")])
        mdf.save(v3)
    assert "MDF version 3.30" in refused(crankcheck, v3)

    whole = unsorted_packed_file()
    cut = tmp_path / "truncated.mf4"
    cut.write_bytes(whole[: len(whole) - 700])
    message = refused(crankcheck, cut)
    assert "truncated" in message, message

    cycle = tmp_path / "cycle.mf4"
    cycle.write_bytes(unsorted_packed_file(self_cycle=True))
    assert "link cycle in the channel list" in refused(crankcheck, cycle)

    misfit = tmp_path / "misfit.mf4"
    misfit.write_bytes(unsorted_packed_file(bad_offset=True))
    message = refused(crankcheck, misfit)
    assert "`u64le`" in message and "20 data bytes" in message, message

    # A DZ block whose data inflates to more than it declares.
    good = tmp_path / "dz.mf4"
    with MDF(version="4.10") as mdf:
        mdf.append([Signal(np.arange(5000.0), np.arange(5000.0) * 0.01, name="x")])
        mdf.save(good, compression=1)
    raw = bytearray(good.read_bytes())
    at = raw.index(b"##DZ")
    declared = struct.unpack_from("<Q", raw, at + 24 + 8)[0]
    struct.pack_into("<Q", raw, at + 24 + 8, declared - 16)
    bomb = tmp_path / "bomb.mf4"
    bomb.write_bytes(bytes(raw))
    assert "inflates beyond" in refused(crankcheck, bomb)


# --- verify on MDF logs -------------------------------------------------------------------------


def test_verify_on_mdf_gives_the_csv_result_bit_for_bit(crankcheck, tmp_path):
    head, data = example_columns()
    path = tmp_path / "same.mf4"
    with MDF(version="4.10") as mdf:
        mdf.append([Signal(data[:, k], data[:, 0], name=head[k]) for k in range(1, len(head))])
        mdf.save(path, compression=2)
    outs = {}
    for log, name in ((EXAMPLE_LOG, "csv"), (path, "mdf")):
        out = tmp_path / name
        run = subprocess.run([crankcheck, "verify", log, "--vehicle", VEHICLE, "--out", out, "--no-plots"],
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        outs[name] = (out / "processed.csv").read_bytes()
    assert outs["csv"] == outs["mdf"]


def aligned(crankcheck: Path, log: Path, vehicle: Path) -> dict[str, np.ndarray]:
    run = subprocess.run([crankcheck, "mdf", "nominated", log, "--vehicle", vehicle], capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    names = lines[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    return {n: values[:, k] for k, n in enumerate(names)}


def numpy_alignment(times: list[np.ndarray], values: list[np.ndarray], discrete: list[bool], rate: float):
    """The alignment rules of docs/mdf4.md, written again with numpy."""
    start = max(t[0] for t in times)
    end = min(t[-1] for t in times)
    count = int(np.floor((end - start) * rate + 1e-9)) + 1
    base = start + np.arange(count) / rate
    out = []
    for t, v, disc in zip(times, values, discrete):
        if disc:
            idx = np.searchsorted(t, base, side="right") - 1
            out.append(v[idx])
            continue
        ratio = (1.0 / rate) / ((t[-1] - t[0]) / (len(t) - 1))
        h = int(np.floor(ratio / 2.0)) if ratio >= 2.0 else 0
        if h:
            finite = ~np.isnan(v)
            padded = np.concatenate([np.zeros(h), np.where(finite, v, 0.0), np.zeros(h)])
            counts = np.concatenate([np.zeros(h), finite.astype(float), np.zeros(h)])
            kernel = np.ones(2 * h + 1)
            smooth = np.convolve(padded, kernel, "valid") / np.convolve(counts, kernel, "valid")
            smooth[~finite] = np.nan
        else:
            smooth = v
        i = np.clip(np.searchsorted(t, base, side="right") - 1, 0, len(t) - 1)
        on = t[i] == base
        j = np.minimum(i + 1, len(t) - 1)
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = (smooth[j] - smooth[i]) / (t[j] - t[i])
            interp = smooth[i] + slope * (base - t[i])
        out.append(np.where(on, smooth[i], interp))
    return base, out


def test_multirate_alignment_matches_numpy_and_verdicts_agree(crankcheck, tmp_path):
    path = tmp_path / "multirate.mf4"
    multirate_file(path, 200.0)
    vehicle = tmp_path / "vehicle.toml"
    text = vehicle_text()
    text = text.replace('oilTemperature = { column = "sVcTc_T_Atf", unit = "degC" }',
                        'oilTemperature = { column = "sVcTc_T_Atf", unit = "degC", group = "CAN 10 ms" }')
    vehicle.write_text(text)
    ours = aligned(crankcheck, path, vehicle)

    signals = {
        "wheelTorqueLeft": ("sVcWts_Tq_WhlFL", 0, lambda x: x),
        "wheelTorqueRight": ("sVcWts_Tq_WhlFR", 0, lambda x: x),
        "engineSpeed": ("sVcEc_n_Eng", 1, lambda x: x * np.pi / 30),
        "turbineSpeed": ("sVcTc_n_Turb", 1, lambda x: x * np.pi / 30),
        "gearboxOutputSpeed": ("sVcTc_n_GbxOut", 1, lambda x: x * np.pi / 30),
        "gear": ("sVcTc_D_GearAT", 1, lambda x: x),
        "oilTemperature": ("sVcTc_T_Atf", 1, lambda x: x + 273.15),
        "lockupClosed": ("sVcTc_B_LockUpClsd", 1, lambda x: x),
        "referenceTorque": ("sVcDtcAtf_Tq_CrShPtCAN", 1, lambda x: x),
    }
    times, values, discrete = [], [], []
    with MDF(path) as mdf:
        for name, (channel, group, to_si) in signals.items():
            sig = mdf.get(channel, group=group)
            times.append(sig.timestamps.astype(float))
            values.append(to_si(sig.samples.astype(float)))
            discrete.append(name in ("gear", "lockupClosed"))
    base, expected = numpy_alignment(times, values, discrete, 100.0)
    assert_close(ours["time"], base, "time")
    for (name, _), exp in zip(signals.items(), expected):
        np.testing.assert_allclose(ours[name], exp, rtol=1e-9, atol=1e-9, err_msg=name)

    # The verdict of the multi-rate file equals the CSV log's.
    verdicts = {}
    for log, name in ((EXAMPLE_LOG, "csv"), (path, "mdf")):
        out = tmp_path / name
        run = subprocess.run([crankcheck, "verify", log, "--vehicle", vehicle, "--out", out, "--no-plots"],
                             capture_output=True, text=True)
        assert run.returncode in (0, 1), run.stderr
        verdicts[name] = (run.returncode, run.stdout.splitlines()[-1].split(":")[0])
    assert verdicts["csv"] == verdicts["mdf"]


def test_nomination_by_source_and_missing_channels(crankcheck, tmp_path):
    path = tmp_path / "multirate.mf4"
    multirate_file(path, 20.0)
    text = vehicle_text()
    vehicle = tmp_path / "vehicle.toml"

    # Two channels named sVcTc_T_Atf: refused without a group, naming both groups.
    vehicle.write_text(text)
    run = subprocess.run([crankcheck, "mdf", "nominated", path, "--vehicle", vehicle], capture_output=True, text=True)
    assert run.returncode == 2
    assert "2 channels are named `sVcTc_T_Atf`" in run.stderr and "group 0" in run.stderr and "group 1" in run.stderr

    # INCA's `name\source`: nominated by name and source.
    picked = text.replace('oilTemperature = { column = "sVcTc_T_Atf", unit = "degC" }',
                          'oilTemperature = { column = "sVcTc_T_Atf", unit = "degC", group = 1 }')
    picked = picked.replace('engineSpeed = { column = "sVcEc_n_Eng", unit = "rpm" }',
                            'engineSpeed = { column = "nEng", unit = "rpm", source = "ETKC:1" }')
    vehicle.write_text(picked)
    ours = aligned(crankcheck, path, vehicle)
    with MDF(path) as mdf:
        n_eng = mdf.get("nEng\\ETKC:1")
        assert_close(ours["engineSpeed"][:50], np.interp(ours["time"][:50], n_eng.timestamps,
                                                         n_eng.samples * np.pi / 30), "engineSpeed")

    # A missing channel lists close names with their groups.
    vehicle.write_text(picked.replace('"sVcTc_n_Turb"', '"sVcTc_n_Turbine"'))
    run = subprocess.run([crankcheck, "mdf", "nominated", path, "--vehicle", vehicle], capture_output=True, text=True)
    assert run.returncode == 2
    assert "no column `sVcTc_n_Turbine`" in run.stderr and "sVcTc_n_Turb (group 1)" in run.stderr


def test_units_from_the_file_are_checked_and_converted(crankcheck, tmp_path):
    head, data = example_columns()
    col = {h: data[:, k] for k, h in enumerate(head)}
    t = col["time"]
    vehicle = tmp_path / "vehicle.toml"
    vehicle.write_text(vehicle_text())

    def write(units: dict) -> Path:
        path = tmp_path / "units.mf4"
        with MDF(version="4.10") as mdf:
            sigs = []
            for h in head[1:]:
                values = col[h] * np.pi / 30 if units.get(h) == "rad/s" else col[h]
                sigs.append(Signal(values, t, name=h, unit=units.get(h, "")))
            mdf.append(sigs)
            mdf.save(path, overwrite=True)
        return path

    # Engine speed recorded in rad/s while nominated in rpm: converted from the file's unit.
    run = subprocess.run([crankcheck, "mdf", "nominated", write({"sVcEc_n_Eng": "rad/s", "sVcTc_T_Atf": "°C"}),
                          "--vehicle", vehicle], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "recorded in `rad/s`, nominated in `rpm`" in run.stderr
    got = np.array([float(line.split(",")[3]) for line in run.stdout.splitlines()[1:]])
    np.testing.assert_allclose(got, col["sVcEc_n_Eng"] * np.pi / 30, rtol=1e-12)

    # A unit of another quantity is refused, naming the channel and both units.
    run = subprocess.run([crankcheck, "verify", write({"sVcEc_n_Eng": "degC"}), "--vehicle", vehicle, "--out",
                          tmp_path / "out", "--no-plots"], capture_output=True, text=True)
    assert run.returncode == 2
    assert "`sVcEc_n_Eng` is recorded in `degC` (temperature)" in run.stderr, run.stderr
    assert not (tmp_path / "out").exists()


def test_written_mdf_is_read_by_asammdf_as_the_csv(crankcheck, tmp_path):
    from conftest import packaged_fmu
    from test_demo import FMUS, THESIS, pack_ssp, read_csv

    ssp = pack_ssp(THESIS / "thesis.ssd", {n: packaged_fmu(n) for n in FMUS}, tmp_path / "thesis.ssp")
    outputs = {}
    for name in ("run.csv", "run.mf4"):
        run = subprocess.run([crankcheck, "cosim", ssp, "--step", "0.01", "--stop-time", "3", "--output",
                              tmp_path / name, "--quiet"], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        outputs[name] = tmp_path / name
    assert not (tmp_path / "run.mf4.partial.csv").exists()
    expected = read_csv(outputs["run.csv"])
    with MDF(outputs["run.mf4"]) as mdf:
        assert mdf.version == "4.10"
        assert len(mdf.groups) == 1
        names = [c.name for c in mdf.groups[0].channels]
        assert names == list(expected)
        # Units from the modelDescriptions (modelDescription/Driveline.xml).
        assert mdf.get("driveline.engineSpeed").unit == "rad/s"
        assert mdf.get("driveline.wheelTorqueLeft").unit == "N.m"
        for name, values in expected.items():
            sig = mdf.get(name)
            np.testing.assert_array_equal(sig.samples.astype(float), values.astype(float), err_msg=name)
            np.testing.assert_array_equal(sig.timestamps, expected["time"], err_msg=name)

    # verify --format mf4: processed.mf4 holds processed.csv's values, torques in N.m.
    out = tmp_path / "verify"
    run = subprocess.run([crankcheck, "verify", EXAMPLE_LOG, "--vehicle", VEHICLE, "--out", out, "--no-plots",
                          "--format", "mf4"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    processed = read_csv(out / "processed.csv")
    with MDF(out / "processed.mf4") as mdf:
        for name, values in processed.items():
            sig = mdf.get(name)
            np.testing.assert_array_equal(sig.samples.astype(float), values, err_msg=name)
        assert mdf.get("crankshaftTorque").unit == "N.m"


def test_spectrum_and_calibrate_on_mdf_give_the_csv_results(crankcheck, tmp_path):
    head, data = example_columns()
    path = tmp_path / "same.mf4"
    with MDF(version="4.10") as mdf:
        mdf.append([Signal(data[:, k], data[:, 0], name=head[k]) for k in range(1, len(head))])
        mdf.save(path, compression=1)
    results = {}
    for log, name in ((EXAMPLE_LOG, "csv"), (path, "mdf")):
        out = tmp_path / name
        for args in (["spectrum", log, "--signal", "engineSpeed", "--vehicle", VEHICLE, "--out", out],
                     ["spectrum", log, "--signal", "sVcVeh_v_Veh", "--vehicle", VEHICLE, "--out", out],
                     ["calibrate", log, "--vehicle", VEHICLE, "--out", out / "residual.csv"]):
            run = subprocess.run([crankcheck, *args], capture_output=True, text=True)
            assert run.returncode == 0, run.stderr
        results[name] = [(out / f).read_bytes() for f in
                         ("spectrum_engineSpeed.csv", "spectrum_sVcVeh_v_Veh.csv", "residual.csv")]
    assert results["csv"] == results["mdf"]
