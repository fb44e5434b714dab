trust:
  window_samples: [1, 2]
