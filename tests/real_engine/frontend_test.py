#!/usr/bin/env python3
"""The test frontend's own checks: when a slice is complete (its header, estimates, layers and
end), and when an attempt that was not lost only whole chunks on the way. Needs neither the
engine nor python3-arcus."""
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "installer", "real-engine"))
import cura_frontend as f  # noqa: E402


def file_of(*layers, count=3):
    return f";FLAVOR:Marlin\n;LAYER_COUNT:{count}\n" + "".join(f";LAYER:{n}\nG1 X{n}\n" for n in layers)


class LayerGap(unittest.TestCase):
    def test_complete(self):
        self.assertIsNone(f.layer_gap(file_of(0, 1, 2)))

    def test_raft_then_model(self):
        self.assertIsNone(f.layer_gap(file_of(-2, -1, 0, 1, 2)))

    def test_missing_layer(self):
        self.assertIn("missing [1]", f.layer_gap(file_of(0, 2)))

    def test_out_of_order(self):
        self.assertIsNotNone(f.layer_gap(file_of(0, 2, 1)))

    def test_layers_without_count(self):
        self.assertEqual(f.layer_gap(";LAYER:0\n"), "layers but no ;LAYER_COUNT")


class Incomplete(unittest.TestCase):
    def result(self, prefix=(";FLAVOR:Marlin\n",), estimates=True):
        return {"prefix": list(prefix), "estimates": {"times": {}, "material_mm3": []} if estimates else None}

    end = ";End of Gcode\n"

    def test_whole(self):
        self.assertIsNone(f.incomplete(self.result(), file_of(0, 1, 2) + self.end))

    def test_header_lost(self):
        # Every layer is there: only the header's absence tells.
        self.assertIn("header", f.incomplete(self.result(prefix=()), file_of(0, 1, 2) + self.end))

    def test_estimates_lost(self):
        self.assertIn("estimates", f.incomplete(self.result(estimates=False), file_of(0, 1, 2) + self.end))

    def test_end_lost(self):
        self.assertIn("End of Gcode", f.incomplete(self.result(), file_of(0, 1, 2)))

    def test_layer_lost(self):
        self.assertIn("missing [1]", f.incomplete(self.result(), file_of(0, 2) + self.end))


class WholeChunksLost(unittest.TestCase):
    final = [";LAYER:0\n", ";LAYER:1\n", ";LAYER:2\n", ";End\n"]

    def test_one_chunk_left_out(self):
        self.assertTrue(f.is_subsequence([";LAYER:0\n", ";LAYER:2\n", ";End\n"], self.final))

    def test_changed_chunk(self):
        self.assertFalse(f.is_subsequence([";LAYER:0\n", ";LAYER:1\nG1 X9\n", ";LAYER:2\n"], self.final))

    def test_reordered(self):
        self.assertFalse(f.is_subsequence([";LAYER:1\n", ";LAYER:0\n"], self.final))

    def test_extra_chunk(self):
        self.assertFalse(f.is_subsequence(self.final + [";LAYER:3\n"], self.final))


if __name__ == "__main__":
    unittest.main()
