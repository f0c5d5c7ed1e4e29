"""The RGD kernel's angle-indexed history when the bit stays stuck: the look-up pointer stays
before the stick while points keep coming, so compaction frees nothing and the history must
grow (it used to write past the arrays' end: heap corruption in a 10-s stick of a soft drive)."""

import numpy as np

from drilltwin.sim import rgd_kernel as K


def test_history_grows_when_compaction_frees_nothing():
    size = 64
    arrays = [np.zeros(size) for _ in range(5)]
    status = np.zeros(6, np.int64)
    y = np.zeros(6)
    for i in range(5 * size):          # the pointer stays at 0, as for a stuck bit
        y[:4] = (i, 2.0 * i, 7.0, 0.0)
        arrays = K._append(float(i), y, *arrays, status)
    h_t, h_u, h_v, h_phi, _ = arrays
    n = int(status[K.S_HLEN])
    assert n == 5 * size and h_t.size >= n and status[K.S_PTR] == 0
    assert np.array_equal(h_t[:n], np.arange(n)) and np.array_equal(h_u[:n], h_t[:n])
    assert np.array_equal(h_v[:n], 2.0 * np.arange(n))
    assert np.all(h_phi[:n] == 7.0)


def test_history_compacts_in_place_when_the_pointer_has_moved():
    size = 64
    arrays = [np.zeros(size) for _ in range(5)]
    status = np.zeros(6, np.int64)
    y = np.zeros(6)
    for i in range(4 * size):          # the pointer follows the newest point, as in rotation
        y[:4] = (i, 0.0, float(i), 1.0)
        arrays = K._append(float(i), y, *arrays, status)
        status[K.S_PTR] = status[K.S_HLEN] - 1
    h_t = arrays[0]
    n = int(status[K.S_HLEN])
    assert h_t.size == size                                # never grown
    assert h_t[n - 1] == 4 * size - 1 and np.all(np.diff(h_t[:n]) == 1.0)
