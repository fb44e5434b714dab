perception: &a
  local_map: *a
