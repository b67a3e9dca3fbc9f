//! The lab PC tracker: OpenCV pipeline from overhead frames to robot poses (arrives with the camera issue).
