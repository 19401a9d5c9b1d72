"""Reading and writing rosbag2 bags with the rosbags library: the one place for types.

Every connection a bag of ours holds carries its message definition in ROS 2 IDL,
built from the interface files installed with each package
(``<share>/<pkg>/msg/<Type>.idl``, ``<share>/<pkg>/srv/<Service>.idl``), as
``ros2 bag record`` does when it stores IDL: one section per type, each introduced by
a line of 80 ``=`` and ``IDL: <type>``. IDL rather than .msg text because

- service event types (``<pkg>/srv/<Service>_Event``, the topics of service
  introspection) can only be named in IDL: rosbags' .msg parser moves every type
  into a ``msg`` namespace, and the installed files hold no ``_Event`` type (rosidl
  generates it), so its three-field struct is written here;
- rosbags computes from the IDL the same RIHS01 type hashes as ROS 2 (checked against
  the ``.json`` type descriptions rosidl installs), while from .msg text it hashes
  ``char`` fields differently (service_msgs/ServiceEventInfo).

rosbags readers (``AnyReader``) check the stored hash against the one they compute
from the stored definition, so both come from here.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Connection, MessageDefinition, MessageDefinitionFormat, Qos
from rosbags.rosbag2 import Reader as Rosbag2Reader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_idl, get_typestore
from rosbags.typesys.store import Typestore

SEPARATOR = '=' * 80 + '\n'
BAG_VERSION = 9  # rosbag2 metadata version of ROS 2 Jazzy

_INCLUDE = re.compile(r'^#include\s+[<"]([\w/]+)\.idl[>"]\s*$', re.MULTILINE)
# Comments: // lines and rosidl's multi-line @verbatim (language="comment", ...)
# annotations. Left out of the stored IDL: four times smaller, ten times faster to parse.
_COMMENT = re.compile(r'^\s*//.*\n|^\s*@verbatim \(language="comment", text=\n(?:.*\n)*?.*"\)\n',
                      re.MULTILINE)
_EVENT = re.compile(r'^(\w+)/srv/(\w+)_Event$')
_EVENT_IDL = """\
module {pkg} {{
  module srv {{
    struct {service}_Event {{
      service_msgs::msg::ServiceEventInfo info;
      sequence<{pkg}::srv::{service}_Request, 1> request;
      sequence<{pkg}::srv::{service}_Response, 1> response;
    }};
  }};
}};
"""


class DefinitionError(LookupError):
    """No installed interface file defines a message type (or it does not parse)."""


def _interface_file(name: str) -> Path:
    """``<share>/<pkg>/<msg|srv>/<Type>.idl``; a service's request and response
    live in the service's file."""
    try:
        pkg, kind, typ = name.split('/')
        share = Path(get_package_share_directory(pkg))
    except (ValueError, PackageNotFoundError) as err:
        raise DefinitionError(f'{name}: no installed package defines it ({err})') from None
    if kind == 'srv':
        typ = re.sub(r'_(Request|Response)$', '', typ)
    path = share / kind / f'{typ}.idl'
    if not path.is_file():
        raise DefinitionError(f'{name}: {path} does not exist')
    return path


def _section(name: str) -> tuple[str, list[str]]:
    """IDL text of one type, without comments and #include lines (rosbags' parser
    takes none), and the types it includes."""
    if event := _EVENT.match(name):
        pkg, service = event.groups()
        return (_EVENT_IDL.format(pkg=pkg, service=service),
                [f'{pkg}/srv/{service}', 'service_msgs/msg/ServiceEventInfo'])
    text = _interface_file(name).read_text()
    idl = _COMMENT.sub('', _INCLUDE.sub('', text))
    return re.sub(r'\n(?:[ \t]*\n)+', '\n', idl).lstrip('\n'), _INCLUDE.findall(text)


def message_definition(msgtype: str) -> MessageDefinition:
    """The IDL definition of ``msgtype`` and of every type it uses, as a bag stores it.

    Raises DefinitionError if an interface file is missing.
    """
    sections: dict[str, str] = {}
    pending = [msgtype]
    while pending:
        name = pending.pop(0)
        if name not in sections:
            sections[name], uses = _section(name)
            pending.extend(uses)
    text = ''.join(f'{SEPARATOR}IDL: {name}\n{idl}' for name, idl in sections.items())
    return MessageDefinition(MessageDefinitionFormat.IDL, text)


@lru_cache(maxsize=None)
def _parse_idl(idl: str) -> dict:
    """rosbags' IDL parser, cached: it takes some 30 ms per type."""
    return get_types_from_idl(idl)


def definition_types(definition: MessageDefinition) -> dict:
    """The rosbags typesdict of an IDL definition (what AnyReader registers from it)."""
    types: dict = {}
    for section in definition.data.split(SEPARATOR)[1:]:
        _, idl = section.split('\n', 1)
        types.update(_parse_idl(idl))
    return types


def typestore(*msgtypes: str) -> Typestore:
    """A rosbags typestore that can (de)serialize ``msgtypes`` and the types they use,
    parsed from their installed definitions (the same ones the bags carry)."""
    store = get_typestore(Stores.EMPTY)
    types: dict = {}
    for msgtype in msgtypes:
        types.update(definition_types(message_definition(msgtype)))
    store.register(types)
    return store


def type_hash(msgtype: str, definition: MessageDefinition) -> str:
    """RIHS01 hash of ``msgtype`` computed from ``definition`` (as AnyReader checks it)."""
    store = get_typestore(Stores.EMPTY)
    store.register(definition_types(definition))
    return store.hash_rihs01(msgtype)


def open_writer(path: str | Path) -> Writer:
    """An opened rosbags Writer of a new mcap bag folder ``path`` (must not exist)."""
    writer = Writer(Path(path), version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    return writer


def add_connection(writer: Writer, topic: str, msgtype: str,
                   offered_qos: list[Qos]) -> Connection:
    """Add ``topic`` of ``msgtype`` to an open writer, with its installed definition,
    type hash and the publishers' offered QoS profiles. Raises DefinitionError."""
    definition = message_definition(msgtype)
    return writer.add_connection(topic, msgtype, msgdef=definition.data,
                                 rihs01=type_hash(msgtype, definition),
                                 offered_qos_profiles=offered_qos)


class _Rosbag2Reader(Rosbag2Reader):
    """A rosbag2 reader that can decode the service event topics of bags that
    ``ros2 bag record --all-services`` wrote.

    rosbag2 stores the raw .srv text as their definition, which rosbags cannot parse
    (and with it the whole bag); such a definition is replaced by the installed IDL
    one (the type hash stays valid: it is computed the same way), or the topic is
    left out when no installed package defines it.
    """

    def open(self) -> None:
        super().open()
        connections = self.storage.connections
        connections[:] = [c for c in map(_decodable, connections) if c is not None]


def _decodable(connection: Connection) -> Connection | None:
    if not _EVENT.match(connection.msgtype) or \
            connection.msgdef.format == MessageDefinitionFormat.IDL:
        return connection
    try:
        return connection._replace(msgdef=message_definition(connection.msgtype))
    except DefinitionError:
        return None


def open_reader(path: str | Path) -> AnyReader:
    """An AnyReader (not yet opened: use ``with``) of the rosbag2 folder ``path``,
    ours or one ``ros2 bag record`` wrote."""
    path = Path(path)
    reader = AnyReader([path])
    if reader.is2:
        reader.readers = [_Rosbag2Reader(path)]
    return reader
