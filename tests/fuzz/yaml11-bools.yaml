name: yes
segments: [{surface: {timeout_s: on}}]
