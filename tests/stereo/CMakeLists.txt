# stereo tests (issue: stereo)
