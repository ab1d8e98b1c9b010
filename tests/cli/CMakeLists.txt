# CLI contract tests (added with the mocap tool)
