"""Persistence (SQLite, standard library): orders, the chain-of-custody audit trail, the mission to resume."""

from rdbot.store.sqlite import SCHEMA_VERSION, AuditEntry, Store, StoredOrder, StoreError

__all__ = ["SCHEMA_VERSION", "AuditEntry", "Store", "StoreError", "StoredOrder"]
