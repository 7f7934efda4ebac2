"""rosbag2 bags through the ``rosbags`` library (no hand-written format): record the graph,
inspect, recover, play back, and turn bags of grasps into datasets. docs/BAGS.md has the
commands and the guarantees.

Public API (rclpy is imported only by what needs it):
- :func:`open_bag` -> :class:`Bag` (topics, types, counts, time range, finished or not);
  :func:`read_raw` / :func:`read_messages`: (topic, type, timestamp ns, bytes | rclpy message)
  in time order; :class:`BagError` for every problem with a bag (one line);
- :class:`BagWriter`: metadata.yaml v8 + MCAP (default) or sqlite3, with ``flush()``;
- :class:`Recorder` / :func:`record`; :class:`Player` / :func:`play`;
- :func:`grasps`, :func:`grasp_sequences`: GraspEvent START..END by sequence_id;
- :func:`dataset_from_bags`: a GraspDataset from bags of the robot's own grasps;
- :func:`recover_bag`: a finished copy of an unfinished or damaged bag;
- :class:`TypeRegistry` / :func:`registry`: message definitions and RIHS01 hashes.
"""

from .dataset import dataset_from_bags
from .grasps import GRASP_EVENT_TOPIC, Grasp, GraspSequence, grasp_sequences, grasps
from .player import Player, play
from .reader import (
    Bag,
    BagError,
    BagMessage,
    RawMessage,
    TopicInfo,
    open_bag,
    read_messages,
    read_raw,
)
from .recorder import Recorder, RecordError, record
from .recover import recover_bag
from .types import TypeRegistry, registry
from .writer import BagWriter

__all__ = [
    "Bag",
    "BagError",
    "BagMessage",
    "BagWriter",
    "GRASP_EVENT_TOPIC",
    "Grasp",
    "GraspSequence",
    "Player",
    "RawMessage",
    "RecordError",
    "Recorder",
    "TopicInfo",
    "TypeRegistry",
    "dataset_from_bags",
    "grasp_sequences",
    "grasps",
    "open_bag",
    "play",
    "read_messages",
    "read_raw",
    "record",
    "recover_bag",
    "registry",
]
