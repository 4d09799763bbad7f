name: x
segments:
  - repeat: 1000
    segments:
      - repeat: 1000
        segments:
          - repeat: 1000
            segments: [{hold: {duration_s: 1}}]
