"""The Dask engine: the only module of fincli that imports dask.

A `LocalCluster` of `workers` process workers with one thread each, listening on 127.0.0.1
only and without the dashboard, or, with `scheduler`, the client of an existing cluster
(`dask scheduler` and `dask worker` processes, dask-jobqueue on a batch system). Work goes in
with `submit(..., pure=False, retries=...)` and comes back with `as_completed`; the engine never
sees what a task computes. A task whose worker dies is given to another worker by the
scheduler (and counts against `retries` only if it raises).

A scheduler runs whatever a connected client sends it, so a cluster on a network is kept to its
owner with TLS: `tls://HOST:PORT` and the client's certificates, from `tls` (CA, certificate,
key files: a `distributed.security.Security` that requires encryption) or from Dask's own
configuration (`distributed.comm.tls.*`, in a YAML file or DASK_DISTRIBUTED__COMM__TLS__...
variables). A plain `tcp://` address to another machine works, with a warning.
"""

from __future__ import annotations

import ipaddress
import logging
import os
import socket
from pathlib import Path

RETRIES = 2
LOCAL_HOSTS = ("localhost", "127.0.0.1", "::1", "")


class EngineError(RuntimeError):
    """The cluster cannot be started or reached (exit 1)."""


class EngineSettingsError(EngineError):
    """The cluster asked for cannot be: a missing certificate file, TLS options without a tls://
    address (exit 2, as a bad input)."""


def _host(address: str) -> str:
    rest = address.split("://", 1)[-1]
    host = rest.rsplit(":", 1)[0] if rest.count(":") == 1 or rest.startswith("[") else rest
    return host.strip("[]")


def is_local(host: str) -> bool:
    """Is `host` this machine (loopback, or one of its own names or addresses)?"""
    if host in LOCAL_HOSTS:
        return True
    try:
        if ipaddress.ip_address(host).is_loopback:
            return True
    except ValueError:
        pass
    try:
        mine = {socket.gethostname(), socket.getfqdn()}
        if host in mine:
            return True
        addrs = {i[4][0] for i in socket.getaddrinfo(host, None)}
        return all(ipaddress.ip_address(a).is_loopback for a in addrs)
    except OSError:
        return False


def plain_warning(scheduler: str | None) -> str | None:
    """A sentence for a tcp:// scheduler on another machine: neither encrypted nor authenticated."""
    if not scheduler or not scheduler.startswith("tcp://") or is_local(_host(scheduler)):
        return None
    return (f"{scheduler} is neither encrypted nor authenticated: anyone who reaches that port can run code on "
            "the cluster. Use a tls:// scheduler and --tls-ca/--tls-cert/--tls-key (README, 'A cluster of your own')")


class Engine:
    def __init__(self, workers: int | None = None, scheduler: str | None = None, tls: dict | None = None):
        """tls: {"ca", "cert", "key"} file paths of the client's certificates (None: Dask's config)."""
        self.workers = workers or os.cpu_count() or 1
        self.scheduler = scheduler
        self.tls = {k: v for k, v in (tls or {}).items() if v}
        self.cluster = self.client = None
        self.check()

    def check(self) -> None:
        """Refuse, before anything is made, what cannot work."""
        if self.tls and not (self.scheduler or "").startswith("tls://"):
            raise EngineSettingsError("--tls-ca, --tls-cert and --tls-key are for a tls:// scheduler "
                                      f"(given: {self.scheduler or 'none, a local cluster'})")
        if self.tls:
            missing = [k for k in ("ca", "cert", "key") if k not in self.tls]
            if missing:
                raise EngineSettingsError("a TLS client needs all three of --tls-ca, --tls-cert, --tls-key "
                                          f"(missing: {', '.join('--tls-' + m for m in missing)})")
            for k, v in self.tls.items():
                if not Path(v).is_file():
                    raise EngineSettingsError(f"--tls-{k}: {v}: no such file")
        elif (self.scheduler or "").startswith("tls://"):
            import dask

            have = [dask.config.get(f"distributed.comm.tls.{k}", None) for k in ("ca-file", "client.cert")]
            if not all(have):
                raise EngineSettingsError(
                    f"{self.scheduler}: this client has no TLS certificates: give --tls-ca, --tls-cert and "
                    "--tls-key, or set distributed.comm.tls.ca-file, .client.cert and .client.key in Dask's "
                    "configuration")

    def security(self):
        """The client's Security: from the options (encryption required), else Dask's config."""
        if not self.tls:
            return None
        from distributed.security import Security

        return Security(tls_ca_file=str(self.tls["ca"]), tls_client_cert=str(self.tls["cert"]),
                        tls_client_key=str(self.tls["key"]), require_encryption=True)

    def __enter__(self):
        import dask
        from dask.distributed import Client, LocalCluster

        try:
            if self.scheduler:
                kw = {"security": self.security()} if self.tls else {}
                self.client = Client(self.scheduler, timeout="10s", **kw)
            else:
                # the nanny holds BLAS and OpenMP to one thread a worker; numba's compiled sums
                # (the lattice, the plate) get the cores shared out too, or the workers' threads
                # outnumber the cores
                env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {})
                share = max(1, (os.cpu_count() or 1) // max(1, self.workers))
                env["NUMBA_NUM_THREADS"] = min(share, int(os.environ.get("NUMBA_NUM_THREADS", share)))
                with dask.config.set({"distributed.nanny.pre-spawn-environ": env}):
                    self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                                host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
        except Exception as e:  # noqa: BLE001 -- OSError, TimeoutError, ssl and TLS set-up errors alike
            self.__exit__(None, None, None)
            where = self.scheduler or "a local cluster"
            raise EngineError(f"cannot reach {where}: {_reason(e)}") from None
        return self

    @property
    def n_workers(self) -> int:
        return len(self.client.scheduler_info().get("workers", {}))

    @property
    def address(self) -> str:
        return self.client.scheduler.address

    def submit(self, fn, task):
        return self.client.submit(fn, task, pure=False, retries=RETRIES)

    def as_completed(self, futures=()):
        from dask.distributed import as_completed

        return as_completed(futures)

    def __exit__(self, exc_type, exc, tb):
        for obj in (self.client, self.cluster):
            if obj is not None:
                try:
                    obj.close()
                except Exception:  # noqa: BLE001 -- closing a cluster that is going away
                    pass
        self.client = self.cluster = None
        return False


def _reason(e: Exception) -> str:
    """One line of why a connection failed (Dask's messages span lines and repeat the cause)."""
    text = " ".join(str(e).split()) or type(e).__name__
    if "SSL" in text or "certificate" in text.lower():
        return f"the TLS handshake failed ({text[:200]}); check the CA, certificate and key"
    if "Timed out" in text or isinstance(e, TimeoutError):
        return (f"no answer in 10 s ({text[:160]}); is the scheduler running there, and does it speak this "
                "protocol (tls:// or tcp://)?")
    return text[:240]
