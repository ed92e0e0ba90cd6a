"""`mitotiani keys`: make robot keys and list them (docs/keys.md); a key is never printed."""
from __future__ import annotations

import argparse
from pathlib import Path

from mitotiani.cli.main import CommandError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "keys", help="make and list the robots' MAC keys",
        description="Robot keys for authenticated frames, one 0600 file per key in a keystore "
                    "folder (default $MITOTIANI_KEYSTORE, else $XDG_CONFIG_HOME/mitotiani/keys, "
                    "else ~/.config/mitotiani/keys). Write one to a robot with "
                    "`mitotiani flash --key NAME --robot-id ID`; a config's [[robots]] key = NAME "
                    "makes the host sign with it.")
    sub = p.add_subparsers(dest="keys_command", metavar="ACTION", required=True)
    new = sub.add_parser("new", help="make a fresh 128-bit key")
    new.add_argument("name", help="the key's name, e.g. the robot's name")
    new.add_argument("--force", action="store_true", help="replace an existing key of that name")
    ls = sub.add_parser("list", help="names and fingerprints of the keys (never the keys)")
    for q in (new, ls):
        q.add_argument("--keystore", type=Path, help="keystore folder (default: see mitotiani keys -h)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mitotiani.keys import KeystoreError, default_keystore, fingerprint, list_keys, load_key, new_key

    try:
        if args.keys_command == "new":
            path = new_key(args.name, args.keystore, force=args.force)
            print(f"made key {args.name} ({fingerprint(load_key(path))}) in {path} (mode 0600)")
            return 0
        folder = args.keystore or default_keystore()
        entries = list_keys(folder)
    except KeystoreError as exc:
        raise CommandError(str(exc)) from exc
    if not entries:
        print(f"no keys in {folder}; make one with `mitotiani keys new NAME`")
        return 0
    print(f"keys in {folder}:")
    for e in entries:
        print(f"  {e.name:<20} {e.fingerprint}" if e.fingerprint else f"  {e.name:<20} unusable: {e.problem}")
    return 0 if all(e.fingerprint for e in entries) else 1
