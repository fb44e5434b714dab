pilots:
  - {id: 1}
