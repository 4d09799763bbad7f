name: !!binary aGk=
