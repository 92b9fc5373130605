#!/usr/bin/env python3
"""Open one MCAP file in the reference readers and print what each of them saw, as JSON.

Usage: check_mcap.py FILE

Stages (each one reads every message of the file; none skips any):

* ``mcap``: the ``mcap`` library. A linear pass (``StreamReader`` with CRC validation) checks
  every chunk CRC and the data-section CRC; the indexed pass (``make_reader(f,
  validate_crcs=True)``) reads the summary and iterates all messages; the summary CRC and the
  attachments' CRCs are checked against the raw bytes.
* ``ros2``: ``mcap-ros2-support`` decodes every message (``DecoderFactory`` +
  ``iter_decoded_messages``) from the ``ros2msg`` schemas embedded in the file.
* ``rosbags``: ``rosbags.highlevel.AnyReader`` opens the bare ``.mcap`` file (rosbags >= 0.11;
  no ``metadata.yaml``), builds its types from the embedded schemas and deserializes every
  message.

Then the per-topic counts of the stages (and of the summary statistics) are compared.

Any exception or disagreement is listed in ``errors`` (``{"stage", "error"}``) and the exit code
is 1; the JSON is always printed on stdout. Exit code 2: bad usage.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import sys
import traceback
import zlib
from pathlib import Path
from typing import Any

SAMPLE_LIST_LIMIT = 64
STAGES = ("mcap", "ros2", "rosbags")


def jsonable(value: Any, depth: int = 0) -> Any:
    """A JSON-friendly copy of a decoded message: bytes become ``{"bytes": len}``."""
    if depth > 32:
        return "<too deep>"
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, (bytes, bytearray, memoryview)):
        return {"bytes": len(value)}
    # numpy arrays (rosbags) and scalars
    if type(value).__module__ == "numpy":
        if getattr(value, "ndim", 0) == 0:
            return jsonable(value.item(), depth + 1)
        if str(value.dtype) in ("uint8", "int8"):
            return {"bytes": int(value.size)}
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [jsonable(v, depth + 1) for v in value[:SAMPLE_LIST_LIMIT]]
        if len(value) > SAMPLE_LIST_LIMIT:
            return {"len": len(value), "head": items}
        return items
    if isinstance(value, dict):
        return {str(k): jsonable(v, depth + 1) for k, v in value.items()}
    if dataclasses.is_dataclass(value):
        # rosbags messages: `__msgtype__` and the constants are ClassVars, annotated as strings
        # that dataclasses does not always recognise.
        annotations = getattr(type(value), "__annotations__", {})
        return {
            f.name: jsonable(getattr(value, f.name), depth + 1)
            for f in dataclasses.fields(value)
            if not str(annotations.get(f.name, "")).startswith(("ClassVar", "typing.ClassVar"))
        }
    slots = getattr(type(value), "__slots__", None)
    if slots:  # mcap-ros2-support messages
        return {name: jsonable(getattr(value, name), depth + 1) for name in slots}
    if hasattr(value, "__dict__"):
        return {k: jsonable(v, depth + 1) for k, v in vars(value).items()}
    return repr(value)


def stage_mcap(path: Path, report: dict, counts: dict) -> None:
    from mcap.reader import make_reader
    from mcap.records import Chunk, DataEnd, Footer, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    out: dict[str, Any] = {"crc_validated": False}
    report["mcap"] = out
    crcs: dict[str, Any] = {}
    out["crcs"] = crcs

    # 1. Linear pass over every record: chunk CRCs and the data-section CRC.
    linear: dict[int, int] = {}
    chunks_with_crc = chunks_without_crc = 0
    data_section_crc = None
    footer = None
    with open(path, "rb") as f:
        reader = StreamReader(f, validate_crcs=True, emit_chunks=True)
        for record in reader.records:
            if isinstance(record, Chunk):
                if record.uncompressed_crc == 0:
                    chunks_without_crc += 1
                else:
                    chunks_with_crc += 1
                inner = breakup_chunk(record, validate_crc=True)
            else:
                inner = [record]
            for rec in inner:
                if isinstance(rec, Message):
                    linear[rec.channel_id] = linear.get(rec.channel_id, 0) + 1
            if isinstance(record, DataEnd):
                data_section_crc = record.data_section_crc
            if isinstance(record, Footer):
                footer = record
    crcs["chunks_with_crc"] = chunks_with_crc
    crcs["chunks_without_crc"] = chunks_without_crc
    crcs["data_section_crc"] = (
        "absent" if not data_section_crc else "ok"
    )  # a wrong one raised above

    # 2. The summary CRC (from summary start up to the footer's CRC field).
    raw = path.read_bytes()
    if footer is None:
        raise ValueError("no footer record")
    if footer.summary_start == 0:
        crcs["summary_crc"] = "no summary"
    elif footer.summary_crc == 0:
        crcs["summary_crc"] = "absent"
    else:
        computed = zlib.crc32(raw[footer.summary_start : len(raw) - 8 - 4])
        if computed != footer.summary_crc:
            raise ValueError(
                f"summary CRC mismatch: footer {footer.summary_crc:#010x}, "
                f"computed {computed:#010x}"
            )
        crcs["summary_crc"] = "ok"

    # 3. Indexed pass: header, summary, every message, metadata, attachments.
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        out["profile"] = header.profile
        out["library"] = header.library
        summary = reader.get_summary()
        out["summary"] = summary is not None
        if summary is not None:
            out["chunk_count"] = len(summary.chunk_indexes)
        topics: dict[str, Any] = {}
        out["topics"] = topics
        by_channel: dict[int, int] = {}
        channels = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            channels[channel.id] = (schema, channel)
            by_channel[channel.id] = by_channel.get(channel.id, 0) + 1
        if summary is not None:
            for cid, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                channels.setdefault(cid, (schema, channel))
        for cid, (schema, channel) in sorted(channels.items()):
            t = topics.setdefault(
                channel.topic,
                {
                    "count": 0,
                    "schema": schema.name if schema else None,
                    "message_encoding": channel.message_encoding,
                    "schema_encoding": schema.encoding if schema else None,
                },
            )
            t["count"] += by_channel.get(cid, 0)
            if cid not in linear and by_channel.get(cid, 0):
                raise ValueError(f"channel {cid} has messages only in the indexed pass")
        linear_topics: dict[str, int] = {}
        for cid, n in linear.items():
            if cid not in channels:
                raise ValueError(f"channel {cid} ({n} messages) unknown to the indexed reader")
            topic = channels[cid][1].topic
            linear_topics[topic] = linear_topics.get(topic, 0) + n
        counts["mcap-linear"] = linear_topics
        counts["mcap"] = {topic: t["count"] for topic, t in topics.items()}

        if summary is not None and summary.statistics is not None:
            stats = summary.statistics
            stat_topics: dict[str, int] = {}
            for cid, n in stats.channel_message_counts.items():
                if cid not in channels:
                    raise ValueError(f"statistics count channel {cid} with no channel record")
                topic = channels[cid][1].topic
                stat_topics[topic] = stat_topics.get(topic, 0) + n
            out["statistics_message_count"] = stats.message_count
            counts["mcap-statistics"] = stat_topics
            if stats.message_count != sum(linear.values()):
                report["errors"].append(
                    {
                        "stage": "mcap",
                        "error": f"statistics message_count {stats.message_count} != "
                        f"{sum(linear.values())} messages in the file",
                    }
                )

        metadata: dict[str, Any] = {}
        for m in reader.iter_metadata():
            metadata[m.name] = dict(m.metadata)
        out["metadata"] = metadata
        out["attachments"] = [a.name for a in reader.iter_attachments()]

        # Attachment CRCs, from the raw records the summary's index points at.
        if summary is None:
            crcs["attachment_crcs"] = "no index"
        else:
            ok = absent = 0
            for idx in summary.attachment_indexes:
                rec = raw[idx.offset : idx.offset + idx.length]
                stored = int.from_bytes(rec[-4:], "little")
                if stored == 0:
                    absent += 1
                    continue
                computed = zlib.crc32(rec[9:-4])
                if computed != stored:
                    raise ValueError(
                        f"attachment {idx.name!r} CRC mismatch: stored {stored:#010x}, "
                        f"computed {computed:#010x}"
                    )
                ok += 1
            crcs["attachments_with_crc"] = ok
            crcs["attachments_without_crc"] = absent

    out["crc_validated"] = True


def stage_ros2(path: Path, report: dict, counts: dict) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, Any] = {}
    report["ros2"] = out
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(
            log_time_order=False
        ):
            t = out.get(channel.topic)
            if t is None:
                t = out[channel.topic] = {"decoded": 0, "sample": jsonable(decoded)}
            t["decoded"] += 1
    counts["ros2"] = {topic: t["decoded"] for topic, t in out.items()}


def stage_rosbags(path: Path, report: dict, counts: dict) -> None:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict[str, Any] = {}
    report["rosbags"] = out
    # The default store is only used when the file embeds no definitions at all; otherwise
    # AnyReader builds its typestore from the file's own ros2msg schemas.
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        for conn in reader.connections:
            out.setdefault(conn.topic, {"count": 0, "msgtype": conn.msgtype, "deserialized": 0})
        for conn, _timestamp, rawdata in reader.messages():
            t = out[conn.topic]
            t["count"] += 1
            msg = reader.deserialize(rawdata, conn.msgtype)
            t["deserialized"] += 1
            if "sample" not in t:
                t["sample"] = jsonable(msg)
    counts["rosbags"] = {topic: t["deserialized"] for topic, t in out.items()}


def compare(report: dict, counts: dict) -> None:
    reference = counts.get("mcap-linear")
    if reference is None:
        return
    for name, seen in counts.items():
        for topic in sorted(set(reference) | set(seen)):
            want, got = reference.get(topic, 0), seen.get(topic, 0)
            if want != got:
                report["errors"].append(
                    {
                        "stage": "compare",
                        "error": f"{name}: topic {topic!r} has {got} messages, "
                        f"the file has {want}",
                    }
                )
    report["message_count"] = sum(reference.values())
    # Both decoders read the same bytes: their first messages must agree field by field.
    ros2, rosbags = report.get("ros2") or {}, report.get("rosbags") or {}
    for topic in sorted(set(ros2) & set(rosbags)):
        a, b = ros2[topic].get("sample"), rosbags[topic].get("sample")
        if a != b:
            report["errors"].append(
                {
                    "stage": "compare",
                    "error": f"topic {topic!r}: first message decodes differently: "
                    f"mcap-ros2-support {json.dumps(a, default=repr)[:500]} vs "
                    f"rosbags {json.dumps(b, default=repr)[:500]}",
                }
            )


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = Path(argv[1])
    report: dict[str, Any] = {"file": str(path), "errors": []}
    counts: dict[str, dict[str, int]] = {}
    versions = {}
    for dist in ("mcap", "mcap-ros2-support", "rosbags"):
        try:
            from importlib.metadata import version

            versions[dist] = version(dist)
        except Exception as err:  # noqa: BLE001
            versions[dist] = f"unknown ({err})"
    report["versions"] = versions
    for stage, func in (("mcap", stage_mcap), ("ros2", stage_ros2), ("rosbags", stage_rosbags)):
        try:
            func(path, report, counts)
        except Exception as err:  # noqa: BLE001
            tb = traceback.format_exc().strip().splitlines()
            report["errors"].append(
                {
                    "stage": stage,
                    "error": f"{type(err).__name__}: {err}",
                    "traceback": tb[-12:],
                }
            )
    compare(report, counts)
    text = json.dumps(report, indent=1, allow_nan=False, default=repr)
    stdout = io.TextIOWrapper(sys.stdout.buffer, encoding="utf-8")
    stdout.write(text + "\n")
    stdout.flush()
    return 1 if report["errors"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
