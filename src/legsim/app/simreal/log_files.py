"""Reading a robot log's file into numeric streams: Parquet and CSV (one table, its time a column),
ROS 1 bags, ROS 2 bags and MCAP files through ``rosbags`` (one stream per topic, its messages'
fields flattened to ``<topic>.<field path>`` columns, timed by the header stamp where the message
has one, else by the bag's log time)."""

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legsim.core.errors import LegsimInputError

TABLE_SUFFIXES = (".parquet", ".csv")
BAG_SUFFIXES = (".bag", ".mcap", ".db3")
NS = 1e-9  # [s] per nanosecond


@dataclass
class Stream:
    """time: (n,) as the file holds it (None: a table, whose time is one of its columns);
    columns: name -> (n,) float."""

    time: np.ndarray | None
    columns: dict[str, np.ndarray]


def read_streams(path: Path) -> list[Stream]:
    """The numeric streams of a log file (a bag directory too). Raises LegsimInputError."""
    where = f"log {str(path)!r}"
    if not path.exists():
        raise LegsimInputError(f"{where}: no such file")
    is_bag_dir = path.is_dir() and (path / "metadata.yaml").exists()
    suffix = path.suffix.lower()
    if not is_bag_dir and suffix not in TABLE_SUFFIXES + BAG_SUFFIXES:
        raise LegsimInputError(f"{where}: unknown log format; allowed: .parquet, .csv, .bag (ROS 1), .mcap, "
                               ".db3 or a ROS 2 bag folder")  # fmt: skip
    if is_bag_dir or suffix in BAG_SUFFIXES:
        return _read_bag(path, where)
    return [Stream(None, _read_table(path, suffix, where))]


def _read_table(path: Path, suffix: str, where: str) -> dict[str, np.ndarray]:
    import pyarrow as pa
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path) if suffix == ".parquet" else pa_csv.read_csv(path)
    except (pa.ArrowInvalid, OSError) as err:
        raise LegsimInputError(f"{where}: not a readable {suffix[1:]} table ({' '.join(str(err).split())[:200]})") from None
    if table.num_rows == 0:
        raise LegsimInputError(f"{where}: no rows")
    columns = {}
    for name, column in zip(table.column_names, table.columns):
        kind = column.type
        if not (pa.types.is_floating(kind) or pa.types.is_integer(kind) or pa.types.is_boolean(kind)
                or pa.types.is_null(kind)):
            continue  # text columns (a robot name, a mode) are not signals
        columns[name] = column.to_numpy(zero_copy_only=False).astype(float)
    return columns


def _read_bag(path: Path, where: str) -> list[Stream]:
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise LegsimInputError(f"{where}: reading bags needs rosbags (pip install 'legsim[simreal]')") from None
    rows: dict[str, tuple[list[float], list[dict[str, float]]]] = {}
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            for connection, log_time_ns, raw in reader.messages():
                message = reader.deserialize(raw, connection.msgtype)
                times, values = rows.setdefault(connection.topic, ([], []))
                times.append(_stamp_s(message, log_time_ns))
                values.append(flatten(message, connection.topic))
    except LegsimInputError:
        raise
    except Exception as err:  # noqa: BLE001 - rosbags raises many kinds for a damaged bag
        raise LegsimInputError(f"{where}: not a readable bag ({type(err).__name__}: {' '.join(str(err).split())[:200]})") from None
    if not rows:
        raise LegsimInputError(f"{where}: the bag holds no messages")
    streams = []
    for times, values in rows.values():
        names = values[0].keys()
        streams.append(Stream(np.array(times), {n: np.array([v.get(n, np.nan) for v in values]) for n in names}))
    return streams


def _stamp_s(message, log_time_ns: int) -> float:
    """The message's header stamp [s] when it has one, else the bag's log time."""
    stamp = getattr(getattr(message, "header", None), "stamp", None)
    if stamp is not None and (stamp.sec or stamp.nanosec):
        return stamp.sec + stamp.nanosec * NS
    return log_time_ns * NS


def flatten(message, prefix: str) -> dict[str, float]:
    """Every numeric field of a deserialised message as ``prefix.field.sub.index`` -> float
    (sequences by index; strings and the header left out)."""
    out: dict[str, float] = {}
    if isinstance(message, (bool, int, float, np.number)):
        out[prefix] = float(message)
    elif isinstance(message, np.ndarray) or isinstance(message, (list, tuple)):
        for i, item in enumerate(message):
            out |= flatten(item, f"{prefix}.{i}")
    elif dataclasses.is_dataclass(message):
        for item in dataclasses.fields(message):
            if item.name != "header":
                out |= flatten(getattr(message, item.name), f"{prefix}.{item.name}")
    return out
