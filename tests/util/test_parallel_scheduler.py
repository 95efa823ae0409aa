"""``--scheduler`` at what is not a working Dask scheduler: one line, within the timeout
(docs/parallel.md): a silent server, HTTP, garbage, bad scheduler files, no workers."""
from __future__ import annotations

import time

import pytest
from _support.fake_servers import fake_server

from linearity._util.errors import UserError
from linearity._util.parallel import dask_client, probe_scheduler, scheduler_address

pytest.importorskip("distributed")


@pytest.mark.parametrize("kind, words", [("silent", "cannot reach a Dask scheduler"),
                                         ("http", "answered, but not in Dask's protocol"),
                                         ("garbage", "answered, but not in Dask's protocol")])
def test_a_server_that_is_not_dask(kind, words):
    with fake_server(kind) as address:
        t = time.monotonic()
        with pytest.raises(UserError, match=words) as e:
            probe_scheduler(address, timeout=1.0)
        assert time.monotonic() - t < 1.0 + 3.0          # the timeout and the probe thread's grace
    assert "\n" not in str(e.value) and address in str(e.value)


@pytest.mark.parametrize("content, words", [(b"{}", 'its "address" is missing'),
                                            (b'{"address": 5}', 'its "address" is 5'),
                                            (b'{"address": "nowhere"}', "its \"address\" is 'nowhere'"),
                                            (b"\xff\xfe\x00garbage" * 20, "UnicodeDecodeError"),
                                            (b"[1, 2", "JSONDecodeError"),
                                            (b"[" * 100000, "RecursionError|JSONDecodeError")])
def test_a_bad_scheduler_file(tmp_path, content, words):
    f = tmp_path / "scheduler.json"
    f.write_bytes(content)
    with pytest.raises(UserError, match=f"not a Dask scheduler file .*({words})"):
        scheduler_address(str(f))


def test_a_scheduler_without_workers():
    import distributed
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://",
                                  dashboard_address=None) as cluster:
        t = time.monotonic()
        with pytest.raises(UserError, match=r"has no workers \(waited 1 s\); start some with: dask worker tcp://"):
            dask_client(cluster.scheduler_address, timeout=1.0)
        assert time.monotonic() - t < 5.0


def test_a_real_scheduler_with_a_worker_is_used():
    import distributed
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
                                  dashboard_address=None) as cluster:
        client, owned = dask_client(cluster.scheduler_address, timeout=5.0)
        try:
            assert owned and client.submit(sum, [1, 2], pure=False).result(timeout=10) == 3
        finally:
            client.close()
