"""Camera geometry from images: ArUco marker detection, ChArUco boards, intrinsics and stereo extrinsics."""
