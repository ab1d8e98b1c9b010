"""Every vector of protocol/vectors/ decodes to its JSON fields and encodes back to its bytes."""

import unittest

from mocap_client import codec, framing, wire
from mocap_client.errors import EncodeError

from . import vectors


class MessageVectors(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.vectors = vectors.load("messages.json")

    def test_every_message_type_has_a_vector(self):
        covered = {vector["type"] for vector in self.vectors}
        self.assertEqual(covered, set(wire.MESSAGE_TYPES))

    def test_document_is_of_the_newest_version(self):
        self.assertEqual(vectors.load_document("messages.json")["protocol_version"],
                         wire.PROTOCOL_VERSION)

    def test_type_codes_match(self):
        for vector in self.vectors:
            self.assertEqual(wire.MESSAGE_TYPES[vector["type"]], vector["type_code"], vector["name"])

    def test_decode(self):
        for vector in self.vectors:
            with self.subTest(vector["name"]):
                frame = bytes.fromhex(vector["hex"])
                result = framing.parse_frame(frame, version=vectors.version_of(vector))
                self.assertEqual(result.status, "complete", result.reason)
                self.assertEqual(result.consumed, len(frame))
                self.assertEqual(result.message.type, vector["type"])
                self.assertEqual(result.message.request_id, vector["request_id"])
                self.assertEqual(result.message.fields, vectors.normalized(vector["fields"]))

    def test_encode(self):
        for vector in self.vectors:
            with self.subTest(vector["name"]):
                frame = codec.encode_frame(vector["type"], vector["request_id"],
                                           vectors.normalized(vector["fields"]),
                                           vectors.version_of(vector))
                self.assertEqual(frame.hex(), vector["hex"])

    def test_a_version_1_clips_is_refused_in_the_newer_layout(self):
        old = [vector for vector in self.vectors if vectors.version_of(vector) == 1]
        self.assertTrue(old)
        for vector in old:
            result = framing.parse_frame(bytes.fromhex(vector["hex"]))
            self.assertEqual(result.status, "bad", vector["name"])
            self.assertEqual(result.error, "malformed_payload")

    def test_frames_split_anywhere_reassemble(self):
        newest = [vector for vector in self.vectors if "version" not in vector]
        stream = b"".join(bytes.fromhex(vector["hex"]) for vector in newest)
        for cut in (1, 7, 16, 17, 100):
            buffer, decoded = bytearray(), []
            for start in range(0, len(stream), cut):
                buffer += stream[start : start + cut]
                while True:
                    result = framing.parse_frame(buffer)
                    if result.status != "complete":
                        self.assertEqual(result.status, "need_more", result.reason)
                        break
                    decoded.append(result.message.type)
                    del buffer[: result.consumed]
            self.assertEqual(decoded, [vector["type"] for vector in newest], f"cut {cut}")


class NegativeVectors(unittest.TestCase):
    def test_each_is_refused_as_specified(self):
        for vector in vectors.load("negative.json"):
            expect = vector["expect"]
            with self.subTest(vector["name"]):
                result = framing.parse_frame(bytes.fromhex(vector["hex"]))
                self.assertEqual(result.status, expect["status"], result.reason)
                self.assertEqual(result.consumed, expect["consumed"])
                if expect["status"] == "bad":
                    self.assertEqual(result.error, expect["error"])
                    self.assertEqual(result.code, expect["code"])
                    self.assertEqual(result.recoverable, expect["recoverable"])
                    self.assertTrue(result.reason.startswith(expect["field"]),
                                    f"{result.reason!r} should start with {expect['field']!r}")


class EncoderValidation(unittest.TestCase):
    def assert_refused(self, type_name, fields, field_prefix):
        with self.assertRaises(EncodeError) as caught:
            codec.encode_frame(type_name, 1, fields)
        self.assertTrue(str(caught.exception).startswith(field_prefix), str(caught.exception))

    def test_refuses_what_the_decoder_would_refuse(self):
        query = {"clip": "run", "mode": "fit", "kind": "world_tips", "bones": [], "times": [0.0]}
        self.assert_refused("QUERY", dict(query, times=[]), "QUERY.time_count")
        self.assert_refused("QUERY", dict(query, times=[float("nan")]), "QUERY.times[0]")
        self.assert_refused("QUERY", dict(query, bones=[2, 2]), "QUERY.bones")
        self.assert_refused("QUERY", dict(query, mode="jog"), "QUERY.mode")
        self.assert_refused("QUERY", dict(query, clip=""), "QUERY.clip")
        self.assert_refused("QUERY", {"clip": "run"}, "QUERY: missing field")
        self.assert_refused("HELLO", {"versions": [], "client_name": ""}, "HELLO.version_count")
        self.assert_refused("TIME", {"client_send_ns": -1}, "TIME.client_send_ns")

    def test_a_version_it_does_not_speak_is_an_encode_error(self):
        with self.assertRaises(EncodeError) as caught:
            codec.encode_frame("STATS", 1, {}, version=wire.PROTOCOL_VERSION + 1)
        self.assertIn(f"protocol version {wire.PROTOCOL_VERSION + 1}", str(caught.exception))


if __name__ == "__main__":
    unittest.main()
