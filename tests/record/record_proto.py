"""Decoding a recording's protobuf messages with the descriptors the recording itself holds."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

_POOLS: dict[str, Any] = {}


def decoder(name: str, schema: bytes) -> Callable[[bytes], Any]:
    """The protobuf parser of message `name` from a recording's FileDescriptorSet."""
    if name not in _POOLS:
        pool = descriptor_pool.DescriptorPool()
        for file in descriptor_pb2.FileDescriptorSet.FromString(schema).file:
            pool.Add(file)
        _POOLS[name] = message_factory.GetMessageClass(pool.FindMessageTypeByName(name))
    return _POOLS[name].FromString
