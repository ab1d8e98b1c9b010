"""Address parsing and clock-sync arithmetic (no server needed)."""

import unittest

from mocap_client import ClockSync, TimeSample, clock_sync_from, parse_endpoint


class Endpoints(unittest.TestCase):
    def test_forms(self):
        self.assertEqual(str(parse_endpoint("127.0.0.1:47800")), "127.0.0.1:47800")
        v6 = parse_endpoint("[::1]:9000")
        self.assertEqual((v6.kind, v6.host, v6.port), ("tcp", "::1", 9000))
        self.assertEqual(str(v6), "[::1]:9000")
        unix = parse_endpoint("unix:/run/mocapd.sock")
        self.assertEqual((unix.kind, unix.path), ("unix", "/run/mocapd.sock"))

    def test_tls_forms(self):
        v4 = parse_endpoint("tls://127.0.0.1:47800")
        self.assertEqual((v4.kind, v4.host, v4.port, v4.tls), ("tcp", "127.0.0.1", 47800, True))
        self.assertEqual(str(v4), "tls://127.0.0.1:47800")
        self.assertEqual(str(parse_endpoint("tls://[::1]:9000")), "tls://[::1]:9000")
        self.assertFalse(parse_endpoint("127.0.0.1:47800").tls)
        for text, fragment in [("tls://unix:/x", "TCP only"), ("tls://host", "missing ':port'")]:
            with self.subTest(text), self.assertRaises(ValueError) as caught:
                parse_endpoint(text)
            self.assertIn(fragment, str(caught.exception))
            self.assertIn(f"'{text}'", str(caught.exception))

    def test_rejections_name_the_problem(self):
        for text, fragment in [("localhost", "missing ':port'"), ("h:0", "1..65535"),
                               ("h:x", "port 'x'"), (":1", "empty host"),
                               ("::1:80", "brackets"), ("[::1", "']'"), ("unix:", "empty")]:
            with self.subTest(text), self.assertRaises(ValueError) as caught:
                parse_endpoint(text)
            self.assertIn(fragment, str(caught.exception))
            self.assertIn(f"'{text}'", str(caught.exception))


def exchange(t0, offset, up, down, work):
    t1 = t0 + up + offset
    return TimeSample(t0, t1, t1 + work, t0 + up + work + down)


class Clock(unittest.TestCase):
    def test_ntp_formulas(self):
        sample = exchange(1000, 5_000_000, 300, 300, 50)
        self.assertEqual(sample.offset_ns, 5_000_000)
        self.assertEqual(sample.delay_ns, 600)
        self.assertEqual(exchange(10**9, -4 * 10**9, 100, 100, 0).offset_ns, -4 * 10**9)
        asymmetric = exchange(0, 1000, 900, 100, 10)
        self.assertEqual(asymmetric.offset_ns, 1000 + (900 - 100) // 2)

    def test_minimum_delay_sample_wins(self):
        sync = clock_sync_from([exchange(0, 1000, 900, 100, 10), exchange(10_000, 1000, 20, 20, 10),
                                exchange(20_000, 1000, 100, 700, 10)])
        self.assertEqual((sync.offset_ns, sync.delay_ns, sync.sample_count), (1000, 40, 3))
        self.assertEqual(ClockSync(2500).server_to_local(10_000), 7500)
        with self.assertRaises(ValueError):
            clock_sync_from([])


if __name__ == "__main__":
    unittest.main()
