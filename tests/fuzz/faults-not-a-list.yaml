faults: {kind: depth_spike}
