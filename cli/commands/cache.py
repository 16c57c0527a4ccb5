"""`meco cache export` and `meco cache import`: move a family's cache between services over the API (an admin
key), the import re-validating every entry in the receiving service's twin, with a progress bar."""

from __future__ import annotations

import argparse
import json
import sys
import time

from tqdm import tqdm

from clients.sdk import APIError, MeCoClient
from service.public import CacheExport

POLL_S = 0.5


def export(args: argparse.Namespace) -> int:
    with MeCoClient(args.url, args.key) as client:
        document = client.export_cache(args.family)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(document.model_dump_json(indent=1))
    print(f"exported {len(document.entries)} {args.family} entries to {args.out} "
          f"(format {document.format} version {document.version})")
    return 0


def import_(args: argparse.Namespace) -> int:
    try:
        document = CacheExport.model_validate(json.loads(args.file.read_text()))
    except (OSError, ValueError) as e:
        print(f"meco: {args.file} is not a cache export: {e}", file=sys.stderr)
        return 2
    with MeCoClient(args.url, args.key) as client:
        try:
            job = client.import_cache(document)
        except APIError as e:
            print(f"meco: the service refused the import: {e}", file=sys.stderr)
            return 1
        with tqdm(total=len(document.entries), desc=f"importing {document.family}", unit="entry",
                  disable=args.quiet) as bar:
            while (out := client.import_job(job)).status not in ("succeeded", "failed"):
                bar.update(out.checked - bar.n)
                time.sleep(POLL_S)
            bar.update(out.checked - bar.n)
    if out.status == "failed":
        print(f"meco: the import failed: {out.error.message if out.error else ''}", file=sys.stderr)
        return 1
    print(f"imported {len(out.imported)} of {out.entries} entries into {document.family}")
    for r in out.refused:
        print(f"  refused {r.id}: {r.reason}")
    return 0


def revalidate(args: argparse.Namespace) -> int:
    with MeCoClient(args.url, args.key) as client:
        families = [args.family] if args.family else sorted(client.info()["k"])
        for family in families:
            job = client.revalidate(family)
            with tqdm(desc=f"revalidating {family}", unit="entry", disable=args.quiet) as bar:
                while (out := client.revalidation(job)).status not in ("succeeded", "failed"):
                    bar.total = out.stale
                    bar.update(out.checked - bar.n)
                    time.sleep(POLL_S)
                bar.total = out.stale
                bar.update(out.checked - bar.n)
            if out.status == "failed":
                print(f"meco: revalidating {family} failed: {out.error.message if out.error else ''}",
                      file=sys.stderr)
                return 1
            print(f"{family}: {out.stale} stale, {len(out.kept)} kept, {len(out.removed)} removed")
            for r in out.removed:
                print(f"  removed {r.id}: {r.reason}")
    return 0
